// The controls: time, mode, orders, weights, exercises, and the manual orders from the on-screen
// controls and the keyboard. Each turns into one protocol message (docs/trainer.md); the server and
// the plant's actuators do the rest (rate limits, dead zone), so nothing is simulated here.

import { fixed } from "./format.js";

const $ = (id) => document.getElementById(id);

// Each manual order: its protocol field, the sample field that reports it, its slider, and whether it
// is a plane (those act in manual mode only).
const MANUAL = {
  stern: { field: "stern_plane_deg", sample: "stern_order_deg", slider: "stern-order", planes: true },
  bow: { field: "bow_plane_deg", sample: "bow_order_deg", slider: "bow-order", planes: true },
  rudder: { field: "rudder_deg", sample: "rudder_order_deg", slider: "rudder-order", planes: false },
  speed: { field: "command_speed_ftps", sample: "command_speed_ftps", slider: "speed-order", planes: false },
};
const KEY_STEP = 1;             // deg (planes, rudder) or ft/s (speed) per key press
const PENDING_MS = 1500;        // a value the user just set is not overwritten by frames still in flight

const KEYS = {
  w: ["stern", +KEY_STEP], s: ["stern", -KEY_STEP],
  ArrowUp: ["bow", +KEY_STEP], ArrowDown: ["bow", -KEY_STEP],
  a: ["rudder", -KEY_STEP], d: ["rudder", +KEY_STEP],
  "+": ["speed", +KEY_STEP], "=": ["speed", +KEY_STEP], "-": ["speed", -KEY_STEP],
};

export function setupControls({ state, send, notice }) {
  const pending = {};           // control name -> time until which frames do not overwrite it
  const dirty = new Set();      // form inputs typed in but not yet sent

  const inManual = () => state.status && state.status.mode === "manual";

  function setManual(name, value) {
    const spec = MANUAL[name];
    const slider = $(spec.slider);
    const clamped = Math.min(Number(slider.max), Math.max(Number(slider.min), value));
    state.manual[spec.field] = clamped;
    pending[name] = performance.now() + PENDING_MS;
    showManual(name, clamped);
    send({ type: "manual", [spec.field]: clamped });
  }

  function nudge(name, step) {
    if (MANUAL[name].planes && !inManual()) {
      notice("The planes take manual orders in manual mode only (key M switches).");
      return;
    }
    setManual(name, (state.manual[MANUAL[name].field] ?? 0) + step);
  }

  function setMode(mode) {
    pending.mode = performance.now() + PENDING_MS;   // frames sent before the switch do not undo the radio
    $(mode === "manual" ? "mode-manual" : "mode-autopilot").checked = true;
    send({ type: "mode", mode });
    if (mode === "manual" && state.last) {
      // take over at the orders the planes have now, so the switch does not jerk them (a saturated
      // order of the 8080's at the plane limit, where the planes stopped)
      const limit = state.hello.limits.plane_limit_deg;
      const held = (deg) => Math.max(-limit, Math.min(limit, deg));
      const orders = { type: "manual", stern_plane_deg: held(state.last.stern_order_deg),
                       bow_plane_deg: held(state.last.bow_order_deg) };
      state.manual.stern_plane_deg = orders.stern_plane_deg;
      state.manual.bow_plane_deg = orders.bow_plane_deg;
      send(orders);
    }
  }

  // time
  $("play-button").addEventListener("click", () => {
    send({ type: "control", action: state.status && state.status.running ? "pause" : "play" });
  });
  $("step-button").addEventListener("click", () => send({ type: "control", action: "step" }));
  $("reset-button").addEventListener("click", () => send({ type: "control", action: "reset" }));
  $("speed-factor").addEventListener("input", (event) => {
    $("speed-factor-value").textContent = `${event.target.value}×`;
    send({ type: "speed", factor: Number(event.target.value) });
  });

  // mode
  for (const radio of document.querySelectorAll('input[name="mode"]')) {
    radio.addEventListener("change", () => setMode(radio.value));
  }

  // orders and weights: sent on submit; typed values are kept until then
  for (const id of ["ordered-depth", "ordered-pitch", "iw1", "iw2", "c1", "c2", "error-limiter"]) {
    $(id).addEventListener("input", () => dirty.add(id));
  }
  $("orders-form").addEventListener("submit", (event) => {
    event.preventDefault();
    send({ type: "orders", ordered_depth_ft: Number($("ordered-depth").value),
           ordered_pitch_deg: Number($("ordered-pitch").value) });
    dirty.delete("ordered-depth");
    dirty.delete("ordered-pitch");
  });
  $("weights-form").addEventListener("submit", (event) => {
    event.preventDefault();
    send({ type: "weights", iw1: Number($("iw1").value), iw2: Number($("iw2").value),
           c1: Number($("c1").value), c2: Number($("c2").value), error_limiter: $("error-limiter").checked });
    for (const id of ["iw1", "iw2", "c1", "c2", "error-limiter"]) dirty.delete(id);
  });

  // manual orders: sliders, the -/+ buttons, the keys
  for (const [name, spec] of Object.entries(MANUAL)) {
    $(spec.slider).addEventListener("input", (event) => {
      if (spec.planes && !inManual()) {
        notice("The planes take manual orders in manual mode only (key M switches).");
        showManual(name, state.manual[spec.field]);
        return;
      }
      setManual(name, Number(event.target.value));
    });
  }
  for (const button of document.querySelectorAll("button[data-nudge]")) {
    button.addEventListener("click", () => nudge(button.dataset.nudge, Number(button.dataset.step)));
  }
  document.addEventListener("keydown", (event) => {
    const target = event.target;
    if (event.ctrlKey || event.metaKey || event.altKey) return;
    // typing in a field, or a slider's and a list's own keys; a radio button (the mode) does not keep them
    if (target.closest && target.closest('input:not([type="radio"]):not([type="checkbox"]), select, textarea')) {
      return;
    }
    const clickable = target.tagName === "BUTTON" || target.type === "radio" || target.type === "checkbox";
    if (clickable && (event.key === " " || event.key === "Enter")) return;
    const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
    if (KEYS[key]) {
      event.preventDefault();   // the arrows would scroll the page
      nudge(...KEYS[key]);
    } else if (key === "0") {
      if (!inManual()) { notice("The planes take manual orders in manual mode only (key M switches)."); return; }
      setManual("stern", 0);
      setManual("bow", 0);
    } else if (key === "m") {
      setMode(inManual() ? "autopilot" : "manual");
    } else if (key === " ") {
      event.preventDefault();
      $("play-button").click();
    } else if (key === ".") {
      send({ type: "control", action: "step" });
    }
  });

  // exercises
  $("exercise-select").addEventListener("change", () => showDescription(state));
  $("exercise-form").addEventListener("submit", (event) => {
    event.preventDefault();
    send({ type: "exercise", name: $("exercise-select").value });
  });
  $("exercise-leave").addEventListener("click", () => send({ type: "exercise", name: null }));
  $("trainee-form").addEventListener("submit", (event) => {
    event.preventDefault();
    dirty.delete("trainee-name");
    send({ type: "trainee", name: $("trainee-name").value });
  });
  $("trainee-name").addEventListener("input", () => dirty.add("trainee-name"));

  // Called with every frame: the controls follow the server's state except where the user is at work.
  return function syncControls() {
    const { status, last } = state;
    if (!status) return;
    $("play-button").textContent = status.running ? "Pause" : "Play";
    if ((pending.mode || 0) < performance.now()) {
      $(status.mode === "manual" ? "mode-manual" : "mode-autopilot").checked = true;
    }
    document.body.dataset.mode = status.mode;
    const factor = $("speed-factor");
    if (document.activeElement !== factor) {
      factor.value = String(status.speed_factor);
      $("speed-factor-value").textContent = `${fixed(status.speed_factor, 0)}×`;
    }
    const follow = (id, value, digits) => {
      if (!dirty.has(id) && document.activeElement !== $(id) && Number.isFinite(value)) {
        $(id).value = fixed(value, digits).replace("\u2212", "-");
      }
    };
    if (last) {
      follow("ordered-depth", last.ordered_depth_ft, 1);
      follow("ordered-pitch", last.ordered_pitch_deg, 1);
    }
    const w = status.weights;
    if (w) {
      follow("iw1", w.iw1, 0);
      follow("iw2", w.iw2, 0);
      follow("c1", w.c1, 2);
      follow("c2", w.c2, 2);
    }
    if (!dirty.has("error-limiter")) $("error-limiter").checked = Boolean(status.error_limiter);
    if (!dirty.has("trainee-name") && document.activeElement !== $("trainee-name")) {
      $("trainee-name").value = status.trainee || "";
    }
    $("results-link").href = status.trainee ? `/results?trainee=${encodeURIComponent(status.trainee)}` : "/results";
    if (!last) return;
    const now = performance.now();
    for (const [name, spec] of Object.entries(MANUAL)) {
      if ((pending[name] || 0) > now || document.activeElement === $(spec.slider)) continue;
      state.manual[spec.field] = last[spec.sample];
      showManual(name, last[spec.sample]);
    }
  };
}

function showManual(name, value) {
  const spec = MANUAL[name];
  if (!Number.isFinite(value)) return;
  $(spec.slider).value = String(value);
  const unit = name === "speed" ? " ft/s" : "°";
  $(`${spec.slider}-value`).textContent = `${fixed(value, 1)}${unit}`;
}

function showDescription(state) {
  const chosen = (state.hello.exercises || []).find((e) => e.name === $("exercise-select").value);
  if (!chosen) { $("exercise-description").textContent = ""; return; }
  const tolerance = Number.isFinite(chosen.tolerance_ft) ? `, tolerance ±${fixed(chosen.tolerance_ft, 1)} ft` : "";
  $("exercise-description").textContent = `${chosen.description} (${fixed(chosen.duration_s, 0)} s${tolerance})`;
}

// The limits the server announced set the controls' ranges.
export function configureControls(state) {
  const { limits, exercises } = state.hello;
  for (const id of ["stern-order", "bow-order", "rudder-order"]) {
    $(id).min = String(-limits.plane_limit_deg);
    $(id).max = String(limits.plane_limit_deg);
  }
  $("speed-order").min = "0";
  $("speed-order").max = String(limits.speed_max_ftps);
  $("ordered-pitch").min = String(-limits.pitch_max_deg);
  $("ordered-pitch").max = String(limits.pitch_max_deg);
  const factor = $("speed-factor");
  factor.min = String(limits.speed_factor_min);
  factor.max = String(limits.speed_factor_max);
  for (const id of ["iw1", "iw2"]) { $(id).min = String(limits.iw_min); $(id).max = String(limits.iw_max); }
  for (const id of ["c1", "c2"]) { $(id).min = String(limits.c_min); $(id).max = String(limits.c_max); }
  $("ordered-depth").min = "0";
  $("ordered-depth").max = String(limits.depth_max_ft);
  const select = $("exercise-select");
  select.replaceChildren(...exercises.map((e) => new Option(e.title, e.name)));
  showDescription(state);
}
