// Number formatting for the readouts and the drawn labels: every number leaves here with its unit.

export const KNOT_FTPS = 1.689;  // 1 kn in ft/s, as in the thesis (docs/CONVENTIONS.md)

const MINUS = "\u2212";

function finite(value) {
  return typeof value === "number" && Number.isFinite(value);
}

// A fixed-point number with a real minus sign; "–" for a missing value.
export function fixed(value, digits) {
  if (!finite(value)) return "–";
  const text = Math.abs(value).toFixed(digits);
  // -0.0 would read as a negative zero
  return value < 0 && Number(text) !== 0 ? MINUS + text : text;
}

export function signed(value, digits) {
  if (!finite(value)) return "–";
  const text = fixed(value, digits);
  return value > 0 && Number(Math.abs(value).toFixed(digits)) !== 0 ? "+" + text : text;
}

export const ft = (value, digits = 1) => `${fixed(value, digits)} ft`;
export const deg = (value, digits = 1) => `${signed(value, digits)}°`;
export const seconds = (value, digits = 1) => `${fixed(value, digits)} s`;

// A compass heading 0.0..359.9° (a heading a hair below zero would otherwise read 360.0°).
export function heading(degrees) {
  if (!finite(degrees)) return "–";
  const h = ((degrees % 360) + 360) % 360;
  return `${(h >= 359.95 ? 0 : h).toFixed(1)}°`;
}

export function speed(ftps) {
  if (!finite(ftps)) return "–";
  return `${fixed(ftps, 2)} ft/s (${fixed(ftps / KNOT_FTPS, 1)} kn)`;
}

// A 16-bit offset-binary D/A word as the thesis writes it (hex with H), with its signed value beside it.
export function word(value) {
  if (!finite(value)) return "–";
  const hex = Math.round(value).toString(16).toUpperCase().padStart(4, "0");
  return `${hex}H (${signed(Math.round(value) - 0x8000, 0)} LSB)`;
}

export function integer(value, unit) {
  if (!finite(value)) return "–";
  return `${Math.round(value).toLocaleString("en-US")} ${unit}`;
}
