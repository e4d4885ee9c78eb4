// The page's text: numeric readouts, the 8080 panel, the exercise scores and the notices.
// Everything drawn on a canvas is also here as text, for a screen reader and for the tests.

import * as fmt from "./format.js";

const $ = (id) => document.getElementById(id);

function text(id, value) {
  const element = $(id);
  if (element.textContent !== value) element.textContent = value;
}

// controller_fmu/channels.py ClampFlag: what the last control pass had to clamp or limit
const CLAMP_FLAGS = [
  [0x0001, "speed below the table (IU clamped to 1)"],
  [0x0002, "speed above the table (IU clamped to 18)"],
  [0x0004, "iw1 clamped"],
  [0x0008, "iw2 clamped"],
  [0x0010, "c1 clamped"],
  [0x0020, "c2 clamped"],
  [0x0040, "depth error limited"],
  [0x0080, "pitch error limited"],
  [0x0100, "stern D/A saturated"],
  [0x0200, "bow D/A saturated"],
];

export function clampWords(flags) {
  if (!Number.isFinite(flags)) return "–";
  const words = CLAMP_FLAGS.filter(([bit]) => flags & bit).map(([, word]) => word);
  return words.length ? words.join(", ") : "none";
}

const SAMPLE_READOUTS = ["depth-readout", "ordered-depth-readout", "pitch-readout", "ordered-pitch-readout",
  "stern-plane-readout", "stern-order-readout", "bow-plane-readout", "bow-order-readout", "rudder-readout",
  "rudder-order-readout", "speed-readout", "command-speed-readout", "heading-readout", "wave-readout",
  "cycles-readout", "busy-readout", "dac-stern-readout", "dac-bow-readout", "controller-stern-readout",
  "controller-bow-readout", "clamp-readout", "table-index-readout"];

export function clearSample() {
  for (const id of SAMPLE_READOUTS) text(id, "–");
}

// An order beyond the plane limit (an 8080 D/A word can ask for +158 deg) is a saturated command: the
// plane stops at the limit. Said in the readout, and marked.
function order(id, orderDeg, limitDeg) {
  const saturated = Number.isFinite(orderDeg) && Math.abs(orderDeg) > limitDeg;
  text(id, saturated ? `${fmt.deg(orderDeg)} saturated command (plane at ±${fmt.fixed(limitDeg, 0)}°)`
    : fmt.deg(orderDeg));
  $(id).classList.toggle("saturated", saturated);
}

export function showSample(s, samplePeriodS, limits) {
  text("depth-readout", fmt.ft(s.depth_ft));
  text("ordered-depth-readout", fmt.ft(s.ordered_depth_ft));
  text("pitch-readout", fmt.deg(s.pitch_deg, 2));
  text("ordered-pitch-readout", fmt.deg(s.ordered_pitch_deg, 2));
  text("stern-plane-readout", fmt.deg(s.stern_plane_deg));
  order("stern-order-readout", s.stern_order_deg, limits.plane_limit_deg);
  text("bow-plane-readout", fmt.deg(s.bow_plane_deg));
  order("bow-order-readout", s.bow_order_deg, limits.plane_limit_deg);
  text("rudder-readout", fmt.deg(s.rudder_deg));
  text("rudder-order-readout", fmt.deg(s.rudder_order_deg));
  text("speed-readout", fmt.speed(s.speed_ftps));
  text("command-speed-readout", fmt.speed(s.command_speed_ftps));
  text("heading-readout", fmt.heading(s.heading_deg));
  text("wave-readout", fmt.ft(s.wave_elevation_ft, 2));
  text("cycles-readout", fmt.integer(s.cycles, "T-states"));
  text("busy-readout", Number.isFinite(s.busy_fraction)
    ? `${fmt.fixed(s.busy_fraction * 100, 2)} % of the ${fmt.seconds(samplePeriodS, 2)} sample period` : "–");
  text("dac-stern-readout", fmt.word(s.dac_stern));
  text("dac-bow-readout", fmt.word(s.dac_bow));
  order("controller-stern-readout", s.controller_stern_order_deg, limits.plane_limit_deg);
  order("controller-bow-readout", s.controller_bow_order_deg, limits.plane_limit_deg);
  text("clamp-readout", clampWords(s.clamp_flags));
  text("table-index-readout", Number.isFinite(s.table_index) ? `${s.table_index} (of 1..18)` : "–");
}

export function showLimits(limits) {
  text("plane-limit-readout", `±${fmt.fixed(limits.plane_limit_deg, 0)}°`);
  text("plane-rate-readout", `${fmt.fixed(limits.plane_rate_deg_s, 1)}°/s`);
  text("rudder-rate-readout", `${fmt.fixed(limits.rudder_rate_deg_s, 1)}°/s`);
  text("dead-zone-readout", `${fmt.fixed(limits.dead_zone_deg, 1)}°`);
  text("depth-limits-readout", Number.isFinite(limits.test_depth_ft)
    ? `${fmt.ft(limits.test_depth_ft, 0)} / ${fmt.ft(limits.collapse_depth_ft, 0)}` : "not given");
}

export function showStatus(status) {
  text("time-readout", fmt.seconds(status.t_s));
  text("end-readout", fmt.integer(status.end_s, "s"));
  text("mode-readout", status.mode);
  text("running-readout", status.running ? "running" : "paused");
  text("speed-factor-readout", `${fmt.fixed(status.speed_factor, 0)}×`);
  text("lag-readout", fmt.seconds(status.lag_s, 2));
  text("autopilot-note", status.mode === "autopilot"
    ? "The 8080's orders drive the planes."
    : "Manual mode: the 8080 still computes its orders (shown here), but the planes follow yours.");
  showExercise(status.exercise);
}

function scoreCells(prefix, score) {
  text(`${prefix}settle`, !score ? "–" : score.settle_time_s === null ? "not settled" : fmt.seconds(score.settle_time_s));
  text(`${prefix}overshoot`, score ? fmt.ft(score.overshoot_ft, 2) : "–");
  text(`${prefix}activity`, score ? `${fmt.fixed(score.plane_activity_deg_s, 2)}°/s` : "–");
  // a drill lost below collapse depth has its measures but no total
  text(`${prefix}total`, !score ? "–" : score.total === null ? "none: boat lost" : `${fmt.fixed(score.total, 1)} points`);
}

let exerciseTitles = {};

export function setExercises(list) {
  exerciseTitles = Object.fromEntries(list.map((e) => [e.name, e.title]));
}

function showExercise(exercise) {
  if (!exercise) {
    text("exercise-status", "no exercise running");
  } else {
    const title = exerciseTitles[exercise.name] || exercise.name;
    text("exercise-status", exercise.done
      ? `${title}: done after ${fmt.seconds(exercise.elapsed_s)}`
      : `${title}: running, ${fmt.seconds(exercise.elapsed_s)}`);
  }
  if (exercise && exercise.failed) text("exercise-status", `${exerciseTitles[exercise.name] || exercise.name}: `
    + `failed: ${exercise.failed}`);
  scoreCells("score-", exercise && exercise.score);
  scoreCells("autopilot-score-", exercise && exercise.autopilot_score);
}

export function showConnection(message) {
  text("connection", message);
}

// A notice fades out on its own; the newest few stay in the page's text.
const NOTICE_S = 8;
const NOTICES_KEPT = 4;

export function notice(message, kind = "info") {
  const box = $("notices");
  const item = document.createElement("p");
  item.className = `notice ${kind}`;
  item.textContent = message;
  box.append(item);
  while (box.children.length > NOTICES_KEPT) box.firstElementChild.remove();
  setTimeout(() => item.remove(), NOTICE_S * 1000);
}
