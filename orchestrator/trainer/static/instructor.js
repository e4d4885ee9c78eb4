// The instructor's page: every live session, one watched with the trainee's instruments, casualties
// injected into it (the plant inputs the server offers, from the plant FMU's model description).

import * as fmt from "./format.js";
import { drawDepthGauge, drawHeadingIndicator, drawPitchIndicator, drawPlaneIndicator, drawSideView,
         drawSpeedIndicator } from "./views.js";

const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.search).get("token") || "";
const state = { hello: null, sessions: [], watched: null, history: [] };
let socket = null;

function notice(message, kind = "info") {
  const item = document.createElement("p");
  item.className = `notice ${kind}`;
  item.textContent = message;
  $("notices").append(item);
  while ($("notices").children.length > 3) $("notices").firstElementChild.remove();
  setTimeout(() => item.remove(), 8000);
}

function send(message) {
  if (socket && socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message));
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  socket = new WebSocket(`${scheme}://${location.host}/instructor/ws?token=${encodeURIComponent(token)}`);
  socket.addEventListener("open", () => { $("connection").textContent = "connected"; });
  socket.addEventListener("close", (e) => {
    $("connection").textContent = `connection closed (code ${e.code}); reconnecting in 2 s`;
    setTimeout(connect, 2000);
  });
  socket.addEventListener("message", (event) => {
    const m = JSON.parse(event.data);
    if (m.type === "hello") onHello(m);
    else if (m.type === "sessions") onSessions(m.sessions);
    else if (m.type === "error") notice(`Refused by the server: ${m.message}`, "error");
    else if (m.type === "done") notice(`${m.reply_to}: done`);
  });
}

// The named casualties (jam dive, jam rise, bow jam, loss of propulsion, flooding at a rate, blow).
function showNamedCasualties(named) {
  const select = $("casualty-name");
  select.replaceChildren(...named.map((c) => new Option(c.title, c.name)));
  $("casualty-name-button").disabled = named.length === 0;
  showRate();
}

function showRate() {
  const chosen = ((state.hello && state.hello.named_casualties) || []).find((c) => c.name === $("casualty-name").value);
  const rate = Boolean(chosen && chosen.rate);
  $("casualty-rate").hidden = !rate;
  $("casualty-rate-label").hidden = !rate;
}

$("casualty-name").addEventListener("change", showRate);
$("casualty-form").addEventListener("submit", (event) => {
  event.preventDefault();
  const name = $("casualty-name").value;
  if (!name || !state.watched) { notice("No session watched, or no casualty chosen.", "error"); return; }
  const at = $("casualty-name-at").value;
  const message = { type: "casualty", session: state.watched, name, at_s: at === "" ? null : Number(at) };
  if (!$("casualty-rate").hidden) message.rate_kg_s = Number($("casualty-rate").value);
  send(message);
});

function onHello(hello) {
  state.hello = hello;
  showNamedCasualties(hello.named_casualties || []);
  const select = $("casualty-input");
  select.replaceChildren(...hello.casualties.map((c) => new Option(`${c.name}${c.unit ? ` (${c.unit})` : ""}`, c.name)));
  $("no-casualties").hidden = hello.casualties.length > 0;
  $("inject-button").disabled = hello.casualties.length === 0;
  showInput();
}

function chosenInput() {
  return (state.hello ? state.hello.casualties : []).find((c) => c.name === $("casualty-input").value);
}

function showInput() {
  const c = chosenInput();
  const flag = c && c.type === "Boolean";
  $("casualty-value").hidden = flag;
  $("casualty-flag-label").hidden = !flag;
  $("casualty-unit").textContent = c ? `${c.type}${c.unit ? `, ${c.unit}` : ""}${c.min !== null ? `, ${c.min}..${c.max}` : ""}` : "";
  $("casualty-description").textContent = c ? c.description : "";
  if (c && !flag && c.start !== null) $("casualty-value").value = String(c.start);
}

function onSessions(sessions) {
  state.sessions = sessions;
  $("no-sessions").hidden = sessions.length > 0;
  const rows = sessions.map(({ session, status, sample }) => {
    const tr = document.createElement("tr");
    tr.dataset.session = session;
    if (session === state.watched) tr.className = "watched";
    const mode = status.gain_source ? `${status.mode}, ${status.gain_source} gains` : status.mode;
    const cells = [session.slice(0, 8), status.trainee || "(no name)", mode, fmt.seconds(status.t_s),
      sample ? fmt.ft(sample.depth_ft) : "–", status.part + (status.lost ? " — LOST" : ""),
      sample ? sample.alarms.join(", ") || "none" : "–",
      [...(status.named_casualties || []).map((c) => `${c.title} (${c.state})`),
       ...status.casualties.map((c) => `${c.input} = ${c.value}`)].join(", ") || "none"];
    for (const text of cells) {
      const td = document.createElement("td");
      td.textContent = text;
      tr.append(td);
    }
    const td = document.createElement("td");
    const watch = document.createElement("button");
    watch.type = "button";
    watch.textContent = "Watch";
    watch.className = "watch-button";
    watch.addEventListener("click", () => { state.watched = session; state.history = []; });
    td.append(watch);
    tr.append(td);
    return tr;
  });
  $("session-table").tBodies[0].replaceChildren(...rows);
  if (!sessions.some((s) => s.session === state.watched)) state.watched = sessions.length ? sessions[0].session : null;
  drawWatched();
}

function drawWatched() {
  const entry = state.sessions.find((s) => s.session === state.watched);
  $("watched").hidden = !entry || !entry.sample;
  if (!entry || !entry.sample) return;
  const { sample, status } = entry;
  const last = state.history[state.history.length - 1];
  if (last && sample.t_s < last.t_s) state.history = [];
  if (!last || sample.t_s !== last.t_s) state.history.push(sample);
  if (state.history.length > 2000) state.history.splice(0, state.history.length - 2000);
  $("watched-id").textContent = entry.session.slice(0, 8);
  $("watched-state").textContent = `${status.running ? "running" : "paused"}, ${fmt.seconds(status.t_s)}`;
  const limits = state.hello.limits;
  drawSideView($("side-view"), sample, state.history);
  drawDepthGauge($("depth-gauge"), sample, limits);
  drawPitchIndicator($("pitch-indicator"), sample);
  drawHeadingIndicator($("heading-indicator"), sample);
  drawSpeedIndicator($("speed-indicator"), sample, limits.speed_max_ftps);
  drawPlaneIndicator($("stern-plane-indicator"), "stern", sample.stern_plane_deg, sample.stern_order_deg,
                     limits.plane_limit_deg, limits.dead_zone_deg);
  drawPlaneIndicator($("bow-plane-indicator"), "bow", sample.bow_plane_deg, sample.bow_order_deg,
                     limits.plane_limit_deg, limits.dead_zone_deg);
  drawPlaneIndicator($("rudder-indicator"), "rudder", sample.rudder_deg, sample.rudder_order_deg,
                     limits.plane_limit_deg, limits.dead_zone_deg);
}

$("casualty-input").addEventListener("change", showInput);
$("inject-form").addEventListener("submit", (event) => {
  event.preventDefault();
  const c = chosenInput();
  if (!c || !state.watched) { notice("No session watched, or no input to set.", "error"); return; }
  const at = $("casualty-at").value;
  send({ type: "inject", session: state.watched, input: c.name,
         value: c.type === "Boolean" ? $("casualty-flag").checked : Number($("casualty-value").value),
         at_s: at === "" ? null : Number(at) });
});
$("clear-button").addEventListener("click", () => send({ type: "clear", session: state.watched }));
$("end-button").addEventListener("click", () => { if (state.watched) send({ type: "end", session: state.watched }); });
connect();

window.instructor = { state, send };
