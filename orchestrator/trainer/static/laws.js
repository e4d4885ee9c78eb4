// The heading autopilot and the trim loop (issue 20): their switches (keys H and T), the ordered heading,
// and the readouts of the ordered heading, the three trim tanks and the pumps' orders. One protocol
// message, "laws" (docs/trainer.md); the 8080 does the steering and the pumping.

import { fixed, heading } from "./format.js";

const $ = (id) => document.getElementById(id);
const SWITCHES = { "heading-autopilot": "heading_autopilot", "trim-control": "trim_control" };
const KEYS = { h: "heading-autopilot", t: "trim-control" };
const PENDING_MS = 1500;   // a switch just thrown is not undone by frames still in flight

export function setupLaws({ state, send }) {
  const pending = {};
  function throwSwitch(id, on) {
    pending[id] = performance.now() + PENDING_MS;
    $(id).checked = on;
    send({ type: "laws", [SWITCHES[id]]: on });
  }
  for (const id of Object.keys(SWITCHES)) {
    $(id).addEventListener("change", () => throwSwitch(id, $(id).checked));
  }
  $("heading-form").addEventListener("submit", (event) => {
    event.preventDefault();
    send({ type: "laws", ordered_heading_deg: Number($("heading-order").value) });
  });
  document.addEventListener("keydown", (event) => {
    const target = event.target;
    if (event.ctrlKey || event.metaKey || event.altKey) return;
    if (target.closest && target.closest('input:not([type="radio"]):not([type="checkbox"]), select, textarea')) return;
    const id = KEYS[event.key.length === 1 ? event.key.toLowerCase() : ""];
    if (id) throwSwitch(id, !$(id).checked);
  });

  // with every frame: the switches follow the server except just after the trainee threw one
  return function syncLaws() {
    const s = state.last;
    if (!s) return;
    const now = performance.now();
    for (const [id, field] of Object.entries(SWITCHES)) {
      if ((pending[id] || 0) < now && typeof s[field] === "boolean") $(id).checked = s[field];
    }
    $("heading-ordered-readout").textContent = Number.isFinite(s.ordered_heading_deg) ? heading(s.ordered_heading_deg) : "–";
    const tons = (v) => (Number.isFinite(v) ? `${fixed(v, 1)} t` : "–");
    const share = (v) => (Number.isFinite(v) ? `${fixed(v * 100, 0)} %` : "–");
    $("trim-forward-readout").textContent = tons(s.forward_trim_tank_t);
    $("trim-after-readout").textContent = tons(s.after_trim_tank_t);
    $("trim-auxiliary-readout").textContent = tons(s.auxiliary_tank_t);
    $("trim-pump-readout").textContent = share(s.trim_pump_order);
    $("trim-ballast-pump-readout").textContent = share(s.ballast_pump_order);
    for (const [id, v] of [["trim-forward-bar", s.forward_trim_tank_t], ["trim-after-bar", s.after_trim_tank_t],
      ["trim-auxiliary-bar", s.auxiliary_tank_t]]) {
      if (Number.isFinite(v)) $(id).value = v;
    }
  };
}
