// The trainer page: one WebSocket to the server (docs/trainer.md), the state its messages build, and
// the redraw. Drawing is in views.js and trends.js, text in readouts.js, input in controls.js.

import { Alarms } from "./alarms.js";
import { configureControls, setupControls } from "./controls.js";
import { setupGains } from "./gains.js";
import { setupLaws } from "./laws.js";
import { setupDrills } from "./drills.js";
import * as readouts from "./readouts.js";
import { TREND_WINDOW_S, TRENDS, drawTrend } from "./trends.js";
import { drawDepthGauge, drawHeadingIndicator, drawPitchIndicator, drawPlaneIndicator, drawSideView,
         drawSpeedIndicator, drawWaiting } from "./views.js";

const $ = (id) => document.getElementById(id);

const state = {
  hello: null,      // the server's hello: session, sample period, limits, exercises
  status: null,     // the latest frame's status
  last: null,       // the latest sample
  history: [],      // the samples of the last TREND_WINDOW_S, oldest first
  manual: {},       // the manual orders as the page knows them (protocol field names)
};

const alarms = new Alarms($("alarms"), $("mute-button"));
let socket = null;
let reconnectDelayS = 1;
const RECONNECT_MAX_S = 30;

function send(message) {
  sendRaw(JSON.stringify(message));
}

function sendRaw(text) {
  if (!socket || socket.readyState !== WebSocket.OPEN) {
    readouts.notice("Not connected: the order was not sent.", "error");
    return;
  }
  socket.send(text);
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  socket = new WebSocket(`${scheme}://${location.host}/ws`);
  readouts.showConnection("connecting…");
  socket.addEventListener("message", (event) => {
    let message;
    try {
      message = JSON.parse(event.data);
    } catch {
      readouts.notice("The server sent something that is not JSON; ignored.", "error");
      return;
    }
    if (message.type === "hello") onHello(message);
    else if (message.type === "frame") onFrame(message);
    else if (message.type === "error") {
      // the message names the field itself ("ordered_depth_ft: must be ..."): not said twice
      readouts.notice(`Refused by the server: ${message.message}`, "error");
    }
  });
  socket.addEventListener("close", (event) => {
    const why = event.reason ? `: ${event.reason}` : "";
    readouts.showConnection(`connection closed (code ${event.code}${why}); reconnecting in ${reconnectDelayS} s`);
    $("csv-link").setAttribute("aria-disabled", "true");
    setTimeout(connect, reconnectDelayS * 1000);
    reconnectDelayS = Math.min(reconnectDelayS * 2, RECONNECT_MAX_S);
  });
}

function onHello(hello) {
  state.hello = hello;
  state.status = null;
  state.last = null;
  state.history = [];
  readouts.clearSample();
  waitForSample();
  reconnectDelayS = 1;
  readouts.showConnection(`connected: session ${hello.session.slice(0, 8)}…`);
  readouts.showLimits(hello.limits);
  readouts.setExercises(hello.exercises);
  alarms.configure(hello.alarms);
  configureControls(state);
  const link = $("csv-link");
  link.href = `/session/${hello.session}.csv`;
  link.download = hello.csv_name;          // the name the server sends it under, and the one shown
  $("csv-name").textContent = hello.csv_name;
  link.removeAttribute("aria-disabled");
}

function onFrame(frame) {
  const restarted = state.last && frame.status.t_s < state.last.t_s;
  if (restarted && !frame.samples.length) {
    // a reset, or an exercise started or left: the old samples belong to another run, and the new
    // run's first sample comes with the first step
    state.history = [];
    state.last = null;
    readouts.clearSample();
    waitForSample();
  }
  for (const sample of frame.samples) {
    // a reset or a new exercise starts the time again: the old trends belong to another run
    if (state.last && sample.t_s < state.last.t_s) state.history = [];
    state.history.push(sample);
    state.last = sample;
  }
  if (state.last) {
    const oldest = state.last.t_s - TREND_WINDOW_S - 1;
    let drop = 0;
    while (drop < state.history.length && state.history[drop].t_s < oldest) drop += 1;
    if (drop) state.history.splice(0, drop);
  }
  state.status = frame.status;
  readouts.showStatus(frame.status);
  if (state.last) readouts.showSample(state.last, state.hello.sample_period_s, state.hello.limits);
  alarms.show(frame.samples.length ? frame.samples : state.last ? [state.last] : [{ alarms: [] }]);
  showPrompts(frame.status);
  syncControls();
  syncLaws();
  syncGains();
  syncDrills();
  draw();   // at once, not on an animation frame: text and drawing always show the same sample
}

function draw() {
  const { last, history, hello } = state;
  if (!last) return;   // the pictures say what to do instead (waitForSample)
  const limits = hello.limits;
  drawSideView($("side-view"), last, history);
  drawDepthGauge($("depth-gauge"), last, limits);
  drawPitchIndicator($("pitch-indicator"), last);
  drawHeadingIndicator($("heading-indicator"), last);
  drawSpeedIndicator($("speed-indicator"), last, limits.speed_max_ftps);
  drawPlaneIndicator($("stern-plane-indicator"), "stern", last.stern_plane_deg, last.stern_order_deg,
                     limits.plane_limit_deg, limits.dead_zone_deg);
  drawPlaneIndicator($("bow-plane-indicator"), "bow", last.bow_plane_deg, last.bow_order_deg,
                     limits.plane_limit_deg, limits.dead_zone_deg);
  drawPlaneIndicator($("rudder-indicator"), "rudder (+ port)", last.rudder_deg, last.rudder_order_deg,
                     limits.plane_limit_deg, limits.dead_zone_deg);
  drawTrend($("trend-depth"), TRENDS.depth, history, limits.plane_limit_deg);
  drawTrend($("trend-pitch"), TRENDS.pitch, history, limits.plane_limit_deg);
  drawTrend($("trend-stern"), TRENDS.stern, history, limits.plane_limit_deg);
  drawTrend($("trend-bow"), TRENDS.bow, history, limits.plane_limit_deg);
}

const PICTURES = ["side-view", "depth-gauge", "pitch-indicator", "heading-indicator", "speed-indicator",
                  "stern-plane-indicator", "bow-plane-indicator", "rudder-indicator",
                  "trend-depth", "trend-pitch", "trend-stern", "trend-bow"];

function waitForSample() {
  for (const id of PICTURES) drawWaiting($(id), "");
}

// The first action, said until the run starts (and again after a reset); the loss of the boat.
function showPrompts(status) {
  $("start-prompt").hidden = Boolean(status.running || status.t_s > 0 || status.lost);
  const banner = $("lost-banner");
  banner.hidden = !status.lost;
  if (status.lost) banner.textContent = `${status.lost.reason}: the boat is lost. Reset (or leave the exercise) to start again.`;
}

// the tabbed panel of the right column: one panel shown at a time
for (const tab of document.querySelectorAll('#tabs [role="tab"]')) {
  tab.addEventListener("click", () => {
    for (const other of document.querySelectorAll('#tabs [role="tab"]')) {
      const chosen = other === tab;
      other.setAttribute("aria-selected", String(chosen));
      $(other.getAttribute("aria-controls")).hidden = !chosen;
    }
  });
}

const syncControls = setupControls({ state, send, notice: readouts.notice });
const syncLaws = setupLaws({ state, send });
const syncGains = setupGains({ state, send });
const syncDrills = setupDrills({ state, send, notice: readouts.notice });
$("trend-window").textContent = `${TREND_WINDOW_S} s`;
waitForSample();
connect();

// For the browser console and the tests: the state, and a way to send a message the controls would not.
window.trainer = { state, send, sendRaw, alarms };
