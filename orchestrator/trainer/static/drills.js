// Casualty drills on the console (docs/trainer.md, "Casualty drills"): the recovery controls (the
// emergency main ballast blow, all stop, full ahead; keys B, X, F), the casualties the boat suffers
// (over the side view), and a drill's own score rows (deepest depth, collapse / surface reached).

import * as fmt from "./format.js";

const $ = (id) => document.getElementById(id);
const FT_M = 0.3048;   // m per ft (docs/CONVENTIONS.md)
const DEG_RAD = Math.PI / 180;

// A held plant input (SI) in the console's units.
function holdText({ input, value }) {
  if (typeof value === "boolean") return `${input.replaceAll("_", " ")} ${value ? "on" : "off"}`;
  if (input === "flooding_rate") return `flooding ${fmt.fixed(value, 0)} kg/s`;
  if (input === "command_speed") return `command speed held at ${fmt.speed(value / FT_M)}`;
  if (input.endsWith("_order")) return `${input.replaceAll("_", " ")} held at ${fmt.deg(value / DEG_RAD)}`;
  return `${input} = ${value}`;
}

export function casualtyText(status) {
  const named = (status.named_casualties || []).map((c) => {
    const when = c.state === "driven" ? "being driven there" : `since ${fmt.seconds(c.since_s)}`;
    const rate = c.name === "flooding" ? ` (${c.holds.map(holdText).join(", ")})` : "";
    return `${c.title}${rate}, ${when}`;
  });
  const raw = (status.casualties || []).map(holdText);
  return [...named, ...raw];
}

export function setupDrills({ state, send, notice }) {
  function blow(on) {
    if (!state.hello || !state.hello.blow) { notice("This plant has no main ballast blow."); return; }
    send({ type: "blow", on });
  }
  const toggleBlow = () => blow(!(state.status && state.status.blow));
  // a speed order as the helm's slider gives it (controls.js sends it and shows it at once)
  function speed(ftps) {
    const slider = $("speed-order");
    slider.value = String(ftps);
    slider.dispatchEvent(new Event("input"));
  }
  const stop = () => speed(0);
  const full = () => speed(state.hello.limits.speed_max_ftps);

  $("drill-blow-button").addEventListener("click", toggleBlow);
  $("drill-stop-button").addEventListener("click", stop);
  $("drill-full-button").addEventListener("click", full);
  const KEYS = { b: toggleBlow, x: stop, f: full };
  document.addEventListener("keydown", (event) => {
    const target = event.target;
    if (event.ctrlKey || event.metaKey || event.altKey || !state.hello) return;
    if (target.closest && target.closest('input:not([type="radio"]):not([type="checkbox"]), select, textarea')) return;
    const action = KEYS[event.key.length === 1 ? event.key.toLowerCase() : ""];
    if (action) {
      event.preventDefault();
      action();
    }
  });

  // Called with every frame.
  return function syncDrills() {
    const { status, hello } = state;
    if (!status) return;
    const button = $("drill-blow-button");
    button.setAttribute("aria-pressed", String(Boolean(status.blow)));
    button.disabled = !hello.blow;
    const lines = casualtyText(status);
    const readout = $("casualty-readout");
    readout.hidden = lines.length === 0;
    const shown = lines.length ? `CASUALTY: ${lines.join("; ")}` : "";
    if (readout.textContent !== shown) readout.textContent = shown;
    showDrillScore(status.exercise, hello);
  };
}

function reached(score) {
  if (!score) return "–";
  if (score.collapse) return "collapse depth: boat lost";
  return score.surfaced ? "surface (sail out)" : "neither";
}

function showDrillScore(exercise, hello) {
  const info = exercise && (hello.exercises || []).find((e) => e.name === exercise.name);
  const drill = Boolean(info && info.casualty);
  $("drill-score-rows").hidden = !drill;
  // a drill's settle time is its time to recover (docs/trainer.md, "Casualty drills")
  const label = $("score-settle").parentElement.firstElementChild;
  const wanted = drill ? "time to recover" : "time to settle";
  if (label.textContent !== wanted) label.textContent = wanted;
  if (!drill) return;
  const set = (id, text) => { if ($(id).textContent !== text) $(id).textContent = text; };
  const mine = exercise.score, autopilot = exercise.autopilot_score;
  set("drill-score-deepest", mine ? fmt.ft(mine.deepest_ft) : "–");
  set("drill-autopilot-deepest", autopilot ? fmt.ft(autopilot.deepest_ft) : "–");
  set("drill-score-reached", reached(mine));
  set("drill-autopilot-reached", reached(autopilot));
}
