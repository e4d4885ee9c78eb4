// The 8080 panel's gain computer (issue 21): the gain source switch ("gains" message: a new start of the
// run, the controller's gain_source being fixed) and what the second 8080 does: busy or idle, the sets
// posted, how long the last took at its clock, when it was posted and the eight gains in use.

import * as fmt from "./format.js";

const $ = (id) => document.getElementById(id);
const PENDING_MS = 1500;   // a switch just thrown is not undone by frames still in flight
const STATES = [1, 2, 3, 4];
const PLANES = ["stern", "bow"];

function text(id, value) {
  const element = $(id);
  if (element.textContent !== value) element.textContent = value;
}

// a posted fp24 gain to 8 significant digits: more than its 16-bit mantissa holds (about 5), so two
// different gains never read alike
function gain(value) {
  if (!Number.isFinite(value)) return "–";
  const digits = Math.abs(value).toLocaleString("en-US", { maximumSignificantDigits: 8 });
  return value < 0 ? `\u2212${digits}` : digits;
}

export function setupGains({ state, send }) {
  let pendingUntil = 0;
  let shownSet = null;        // gain_solutions of the set in the table
  let previous = null;        // the set before it: the cells that changed are marked
  for (const source of ["table", "computed"]) {
    $(`gain-source-${source}`).addEventListener("change", () => {
      pendingUntil = performance.now() + PENDING_MS;
      send({ type: "gains", gain_source: source });
    });
  }

  return function syncGains() {
    const { hello, status, last: s } = state;
    const offered = Boolean(hello && hello.gain_computer);
    $("gain-computer").hidden = !offered;
    if (!offered || !status) return;
    const source = status.gain_source;
    if (pendingUntil < performance.now()) $(`gain-source-${source}`).checked = true;
    if (!s) {
      for (const id of ["gain-source-readout", "gain-busy-readout", "gain-cycles-readout", "gain-posted-readout"]) {
        text(id, "–");
      }
      return;
    }
    const w = status.weights;
    // IU is 1..18 from the first pass on (0 before it: no row chosen yet)
    const row = s.table_index >= 1
      ? `${s.table_index} kn row, iw1 ${w.iw1}, iw2 ${w.iw2}, ÷ c ${fmt.fixed(w.c1, 1)} / ${fmt.fixed(w.c2, 1)}`
      : "its row chosen at the first pass";
    const computed = source === "computed";
    const posted = s.gain_solutions;
    if (!computed) text("gain-source-readout", `table, ${row}`);
    else {
      text("gain-source-readout", posted ? `computed: the newest of ${posted} ${posted === 1 ? "set" : "sets"} posted`
        : "computed: zero plane orders (no gains) until the first set");
    }
    if (!computed) text("gain-busy-readout", "not used (table)");
    else if (s.gain_computer_busy) {
      text("gain-busy-readout", `solving since ${fmt.seconds(s.gain_solving_since_s, 1)}`
        + ` (${fmt.seconds(s.t_s - s.gain_solving_since_s, 1)} so far)`);
    } else text("gain-busy-readout", "idle (inputs as last solved)");
    const mhz = hello.gain_computer.clock_hz / 1e6;
    text("gain-cycles-readout", computed && posted
      ? `${fmt.integer(s.gain_solution_cycles, "T-states")} = ${fmt.seconds(s.gain_solution_s, 3)} at ${fmt.fixed(mhz, 0)} MHz`
      : "–");
    text("gain-posted-readout", computed && Number.isFinite(s.gain_posted_s)
      ? `at ${fmt.seconds(s.gain_posted_s, 2)}, ${fmt.seconds(s.t_s - s.gain_posted_s, 1)} ago` : "–");
    const gains = computed ? s.gains : null;
    if (gains && s.gain_solutions !== shownSet) {
      previous = shownSet === null ? null : currentCells();
      shownSet = s.gain_solutions;
    } else if (!gains) {
      shownSet = previous = null;
    }
    for (const plane of PLANES) {
      for (const i of STATES) {
        const id = `gain-${plane}-${i}`;
        text(id, gains ? gain(gains[plane][i - 1]) : "–");
        $(id).classList.toggle("changed", Boolean(previous && gains && previous[id] !== $(id).textContent));
      }
    }
    text("gain-table-note", !computed
      ? "Table: the ROM row above is in use; its gains are no FMU output, so none are shown."
      : !gains ? "No set posted yet: the depth and pitch law gives the planes zero orders."
        : s.gain_computer_busy ? "Solving: the planes fly on this set until the new one is posted."
          : "Bold: changed by the last post.");
  };
}

function currentCells() {
  const cells = {};
  for (const plane of PLANES) for (const i of STATES) cells[`gain-${plane}-${i}`] = $(`gain-${plane}-${i}`).textContent;
  return cells;
}
