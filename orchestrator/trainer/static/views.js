// The drawn instruments: side view, depth gauge, pitch indicator, plane indicators.
// Each draw function also writes what it drew (pixel positions, angles) into the canvas's data
// attributes, so a test can check that the drawing moves and not only the text.

import { KNOT_FTPS, deg, fixed, heading, seconds, speed } from "./format.js";

const RAD = Math.PI / 180;
const COLORS = {
  sky: "#dcecf7", seaTop: "#2d6d9a", seaBottom: "#0b2238", surface: "#e8f4ff", hull: "#1b1b1b",
  sail: "#2b2b2b", order: "#ffd24a", trail: "rgba(255,255,255,0.45)", scale: "#e8f0f8", ink: "#1d2733",
  dial: "#f6f8fa", needle: "#c62828", actual: "#1565c0", limit: "#c62828", deadZone: "rgba(0,0,0,0.12)",
};

// A cleared canvas with the drawing state at its defaults (a canvas keeps alignment, dashes and widths
// from one draw to the next).
function context(canvas) {
  const ctx = canvas.getContext("2d");
  ctx.reset();
  return ctx;
}

function setData(canvas, values) {
  for (const [key, value] of Object.entries(values)) {
    canvas.dataset[key] = typeof value === "number" ? value.toFixed(4) : String(value);
  }
}

// A round instrument's face, drawn on a cleared canvas: its context, centre and radius (px), and rim(a, k),
// the point at angle a (rad, clockwise from 3 o'clock) and k radii from the centre.
function dial(canvas) {
  const ctx = context(canvas);
  const cx = canvas.width / 2;
  const cy = canvas.height / 2;
  const r = Math.min(cx, cy) - 6;
  ctx.fillStyle = COLORS.dial;
  ctx.strokeStyle = COLORS.ink;
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.arc(cx, cy, r, 0, 2 * Math.PI);
  ctx.fill();
  ctx.stroke();
  const rim = (a, k) => [cx + Math.cos(a) * r * k, cy + Math.sin(a) * r * k];
  return { ctx, cx, cy, r, rim };
}

// A dial's order as a yellow bug on the rim (radius bugPx) and its value as the needle from the centre.
function bugAndNeedle({ ctx, cx, cy, rim }, bugAngle, needleAngle, bugPx) {
  ctx.fillStyle = "#d4a000";
  ctx.beginPath();
  ctx.arc(...rim(bugAngle, 0.9), bugPx, 0, 2 * Math.PI);
  ctx.fill();
  ctx.strokeStyle = COLORS.needle;
  ctx.lineWidth = 3;
  ctx.beginPath();
  ctx.moveTo(cx, cy);
  ctx.lineTo(...rim(needleAngle, 0.85));
  ctx.stroke();
}

// Before a run's first sample there is nothing to draw but what starts it.
export function drawWaiting(canvas, message) {
  const ctx = context(canvas);
  ctx.fillStyle = COLORS.dial;
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = COLORS.ink;
  ctx.font = "14px sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  if (message) ctx.fillText(message, canvas.width / 2, canvas.height / 2);
  for (const key of Object.keys(canvas.dataset)) delete canvas.dataset[key];
}

// --- side view ----------------------------------------------------------------------------------------

// The vertical window: 220 ft over the canvas height (a 60 ft change moves the boat a quarter of it).
// It pages in steps of 180 ft rather than following the boat, so a dive is seen as the boat moving down.
export const SIDE_VIEW_SPAN_FT = 220;
const SIDE_VIEW_TOP_FT = -20;
const SIDE_VIEW_PAGE_FT = 180;
const TRAIL_S = 120;            // the track behind the boat: the last 120 s of simulated time
const HULL_LENGTH_FT = 300;     // the default vehicle's length (hypothetical-sub); hull drawn to scale
const HULL_DIAMETER_FT = 30;
const SAIL = { fromBowFt: 70, lengthFt: 40, heightFt: 22 };

export function sideViewWindow(depthFt, orderFt) {
  const deepest = Math.max(depthFt, orderFt, 0);
  const page = Math.max(0, Math.floor((deepest + HULL_DIAMETER_FT - SIDE_VIEW_TOP_FT - SIDE_VIEW_SPAN_FT)
                                      / SIDE_VIEW_PAGE_FT) + 1);
  return SIDE_VIEW_TOP_FT + page * SIDE_VIEW_PAGE_FT;
}

export function drawSideView(canvas, sample, history) {
  const ctx = context(canvas);
  const { width, height } = canvas;
  const topFt = sideViewWindow(sample.depth_ft, sample.ordered_depth_ft);
  const pxPerFt = height / SIDE_VIEW_SPAN_FT;
  const y = (depthFt) => (depthFt - topFt) * pxPerFt;
  const boatX = width * 0.6;
  const pxPerS = boatX / TRAIL_S;
  const xAt = (t) => boatX - (sample.t_s - t) * pxPerS;

  // sky and sea; the sea surface is the wave elevation at the boat over the trail's time, drawn behind it
  const surfaceY = y(0);
  ctx.fillStyle = COLORS.sky;
  ctx.fillRect(0, 0, width, height);
  const sea = ctx.createLinearGradient(0, Math.max(0, surfaceY), 0, height);
  sea.addColorStop(0, COLORS.seaTop);
  sea.addColorStop(1, COLORS.seaBottom);
  ctx.fillStyle = sea;
  ctx.beginPath();
  ctx.moveTo(0, height);
  const wave = (s) => y(-(s.wave_elevation_ft || 0));  // elevation is up, depth is down
  const trail = history.filter((s) => s.t_s >= sample.t_s - TRAIL_S);
  ctx.lineTo(0, trail.length ? wave(trail[0]) : surfaceY);
  for (const s of trail) ctx.lineTo(xAt(s.t_s), wave(s));
  ctx.lineTo(boatX, wave(sample));
  ctx.lineTo(width, wave(sample));
  ctx.lineTo(width, height);
  ctx.closePath();
  ctx.fill();
  ctx.strokeStyle = COLORS.surface;
  ctx.lineWidth = 1.5;
  ctx.stroke();

  // depth scale every 20 ft
  ctx.fillStyle = COLORS.scale;
  ctx.strokeStyle = COLORS.scale;
  ctx.font = "11px sans-serif";
  ctx.textBaseline = "middle";
  ctx.lineWidth = 1;
  for (let d = Math.ceil(topFt / 20) * 20; d <= topFt + SIDE_VIEW_SPAN_FT; d += 20) {
    if (d < 0) continue;
    ctx.beginPath();
    ctx.moveTo(0, y(d));
    ctx.lineTo(d % 100 === 0 ? 14 : 8, y(d));
    ctx.stroke();
    if (d % 40 === 0 && d > 0) ctx.fillText(`${d} ft`, 16, y(d));
  }

  // ordered depth
  const orderY = y(sample.ordered_depth_ft);
  ctx.strokeStyle = COLORS.order;
  ctx.setLineDash([10, 6]);
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(0, orderY);
  ctx.lineTo(width, orderY);
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.fillStyle = COLORS.order;
  ctx.textAlign = "right";
  ctx.fillText(`ordered ${fixed(sample.ordered_depth_ft, 0)} ft`, width - 6, orderY - 9);
  ctx.textAlign = "left";

  // the boat's track
  ctx.strokeStyle = COLORS.trail;
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  trail.forEach((s, i) => (i ? ctx.lineTo(xAt(s.t_s), y(s.depth_ft)) : ctx.moveTo(xAt(s.t_s), y(s.depth_ft))));
  ctx.stroke();

  // the hull, to scale, at its depth (centre of mass) and pitch (bow up is anticlockwise on screen)
  const boatY = y(sample.depth_ft);
  const length = HULL_LENGTH_FT * pxPerFt;
  const radius = HULL_DIAMETER_FT * pxPerFt / 2;
  ctx.save();
  ctx.translate(boatX, boatY);
  ctx.rotate(-sample.pitch_deg * RAD);
  ctx.fillStyle = COLORS.sail;
  const sailX = length / 2 - SAIL.fromBowFt * pxPerFt - SAIL.lengthFt * pxPerFt;
  ctx.fillRect(sailX, -radius - SAIL.heightFt * pxPerFt, SAIL.lengthFt * pxPerFt, SAIL.heightFt * pxPerFt + 1);
  ctx.fillStyle = COLORS.hull;
  ctx.beginPath();
  ctx.moveTo(length / 2, 0);                                     // bow to the right
  ctx.quadraticCurveTo(length / 2, -radius, length / 2 - 2 * radius, -radius);
  ctx.lineTo(-length / 2 + 3 * radius, -radius);
  ctx.lineTo(-length / 2, -radius * 0.25);                       // the tapered stern
  ctx.lineTo(-length / 2, radius * 0.25);
  ctx.lineTo(-length / 2 + 3 * radius, radius);
  ctx.lineTo(length / 2 - 2 * radius, radius);
  ctx.quadraticCurveTo(length / 2, radius, length / 2, 0);
  ctx.fill();
  ctx.restore();

  // time and speed in the picture's corner (dark on the sky, light on the sea when the view is deep)
  ctx.fillStyle = surfaceY > 20 ? COLORS.ink : COLORS.scale;
  ctx.font = "12px sans-serif";
  ctx.textAlign = "right";
  ctx.textBaseline = "top";
  ctx.fillText(`t = ${seconds(sample.t_s)}   ${speed(sample.speed_ftps)}`, width - 6, 4);

  setData(canvas, { boatXPx: boatX, boatYPx: boatY, pitchDeg: sample.pitch_deg, orderYPx: orderY,
                    surfaceYPx: wave(sample), windowTopFt: topFt, pxPerFt });
}

// --- depth gauge ----------------------------------------------------------------------------------------

const GAUGE_SWEEP_DEG = 270;    // 0 ft at the lower left, full scale at the lower right

// The gauge's full scale: a round figure above the collapse depth (else the deepest order), so the
// needle reaches collapse on the dial; beyond full scale it stops at the last mark and says so.
export function gaugeFullScaleFt(limits) {
  const deepest = Math.max(limits.collapse_depth_ft || 0, limits.depth_max_ft);
  const step = deepest > 1000 ? 500 : 100;
  return Math.ceil((deepest * 1.02) / step) * step;
}

export function drawDepthGauge(canvas, sample, limits) {
  const fullScaleFt = gaugeFullScaleFt(limits);
  const face = dial(canvas);
  const { ctx, cx, cy, r, rim } = face;
  const angle = (depthFt) => (135 + GAUGE_SWEEP_DEG * Math.min(Math.max(depthFt / fullScaleFt, 0), 1)) * RAD;
  // from the test depth on, the rim is red (collapse depth: a heavy mark)
  for (const [fromFt, toFt, width] of [[limits.test_depth_ft, fullScaleFt, 4], [limits.collapse_depth_ft, null, 0]]) {
    if (!Number.isFinite(fromFt)) continue;
    ctx.strokeStyle = COLORS.limit;
    ctx.lineWidth = width || 3;
    ctx.beginPath();
    if (toFt !== null) ctx.arc(cx, cy, r * 0.97, angle(fromFt), angle(toFt));
    else { ctx.moveTo(...rim(angle(fromFt), 0.72)); ctx.lineTo(...rim(angle(fromFt), 1.0)); }
    ctx.stroke();
  }
  ctx.strokeStyle = COLORS.ink;
  ctx.lineWidth = 2;
  ctx.fillStyle = COLORS.ink;
  ctx.font = "10px sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  const step = fullScaleFt / 10;
  for (let i = 0; i <= 10; i += 1) {
    const a = angle(i * step);
    ctx.beginPath();
    ctx.moveTo(...rim(a, 0.82));
    ctx.lineTo(...rim(a, 0.95));
    ctx.stroke();
    if (i % 2 === 0) ctx.fillText(`${fixed(i * step, 0)}`, ...rim(a, 0.66));
  }
  // the ordered depth as a yellow bug on the rim
  const orderAngle = angle(sample.ordered_depth_ft);
  const needleAngle = angle(sample.depth_ft);
  bugAndNeedle(face, orderAngle, needleAngle, 5);
  const offScale = sample.depth_ft > fullScaleFt;
  ctx.fillStyle = offScale ? COLORS.limit : COLORS.ink;
  ctx.font = "bold 13px sans-serif";
  ctx.fillText(`${fixed(sample.depth_ft, 1)} ft`, cx, cy + r * 0.45);
  ctx.font = "10px sans-serif";
  ctx.fillText(offScale ? `beyond ${fixed(fullScaleFt, 0)} ft` : "depth (ft)", cx, cy + r * 0.25);
  setData(canvas, { needleDeg: needleAngle / RAD, orderDeg: orderAngle / RAD, fullScaleFt,
                    offScale: String(offScale) });
}

// --- heading and speed --------------------------------------------------------------------------------

export function drawHeadingIndicator(canvas, sample) {
  const { ctx, cx, cy, r, rim } = dial(canvas);
  // a card that turns: the heading is under the lubber line at the top
  const headingDeg = sample.heading_deg || 0;
  ctx.font = "10px sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.fillStyle = COLORS.ink;
  ctx.lineWidth = 1;
  for (let d = 0; d < 360; d += 10) {
    const a = (d - headingDeg - 90) * RAD;
    const inner = d % 30 === 0 ? 0.8 : 0.88;
    ctx.beginPath();
    ctx.moveTo(...rim(a, inner));
    ctx.lineTo(...rim(a, 0.97));
    ctx.stroke();
    if (d % 90 === 0) ctx.fillText("NESW"[d / 90], ...rim(a, 0.66));
  }
  ctx.strokeStyle = COLORS.needle;
  ctx.lineWidth = 3;
  ctx.beginPath();
  ctx.moveTo(cx, cy - r * 0.98);
  ctx.lineTo(cx, cy - r * 0.72);
  ctx.stroke();
  ctx.font = "bold 13px sans-serif";
  ctx.fillText(heading(sample.heading_deg), cx, cy + r * 0.1);
  ctx.font = "10px sans-serif";
  ctx.fillText("heading", cx, cy + r * 0.35);
  setData(canvas, { headingDeg });
}

export function drawSpeedIndicator(canvas, sample, fullScaleFtps) {
  const face = dial(canvas);
  const { ctx, cx, cy, r, rim } = face;
  const angle = (v) => (135 + GAUGE_SWEEP_DEG * Math.min(Math.max(v / fullScaleFtps, 0), 1)) * RAD;
  ctx.font = "10px sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.fillStyle = COLORS.ink;
  ctx.lineWidth = 1.5;
  for (let v = 0; v <= fullScaleFtps; v += 5) {
    const a = angle(v);
    ctx.beginPath();
    ctx.moveTo(...rim(a, 0.84));
    ctx.lineTo(...rim(a, 0.95));
    ctx.stroke();
    if (v % 10 === 0) ctx.fillText(`${v}`, ...rim(a, 0.68));
  }
  const a = angle(sample.speed_ftps);
  bugAndNeedle(face, angle(sample.command_speed_ftps), a, 4);
  ctx.fillStyle = COLORS.ink;
  ctx.font = "bold 12px sans-serif";
  ctx.fillText(`${fixed(sample.speed_ftps / KNOT_FTPS, 1)} kn`, cx, cy + r * 0.42);
  ctx.font = "10px sans-serif";
  ctx.fillText("speed (ft/s)", cx, cy + r * 0.22);
  setData(canvas, { needleDeg: a / RAD });
}

// --- pitch indicator ----------------------------------------------------------------------------------

// Pitch is a few degrees; the indicator spreads it three times so that is readable, with its scale
// labelled in true degrees.
export const PITCH_SCALE = 3;

export function drawPitchIndicator(canvas, sample) {
  const { ctx, cx, cy, r, rim } = dial(canvas);
  ctx.font = "10px sans-serif";
  ctx.textBaseline = "middle";
  ctx.fillStyle = COLORS.ink;
  ctx.lineWidth = 1;
  for (let p = -25; p <= 25; p += 5) {    // ticks on the right-hand rim, bow up above the horizontal
    const a = -p * PITCH_SCALE * RAD;
    ctx.beginPath();
    ctx.moveTo(...rim(a, 0.86));
    ctx.lineTo(...rim(a, 0.97));
    ctx.stroke();
    if (p % 10 === 0) {
      ctx.textAlign = "right";
      ctx.fillText(`${p > 0 ? "+" : ""}${p}°`, ...rim(a, 0.82));
    }
  }
  const bug = -sample.ordered_pitch_deg * PITCH_SCALE * RAD;
  ctx.fillStyle = "#d4a000";
  ctx.beginPath();
  ctx.arc(cx + Math.cos(bug) * r * 0.92, cy + Math.sin(bug) * r * 0.92, 4, 0, 2 * Math.PI);
  ctx.fill();
  // the boat's axis
  const a = -sample.pitch_deg * PITCH_SCALE * RAD;
  ctx.strokeStyle = COLORS.hull;
  ctx.lineWidth = 6;
  ctx.lineCap = "round";
  ctx.beginPath();
  ctx.moveTo(cx - Math.cos(a) * r * 0.55, cy - Math.sin(a) * r * 0.55);
  ctx.lineTo(cx + Math.cos(a) * r * 0.7, cy + Math.sin(a) * r * 0.7);
  ctx.stroke();
  ctx.lineCap = "butt";
  ctx.fillStyle = COLORS.ink;
  ctx.textAlign = "center";
  ctx.font = "10px sans-serif";
  ctx.fillText(`pitch (×${PITCH_SCALE})`, cx, cy - r * 0.45);
  ctx.font = "bold 13px sans-serif";
  ctx.fillText(deg(sample.pitch_deg, 2), cx, cy + r * 0.45);
  setData(canvas, { axisDeg: -a / RAD });
}

// --- plane indicators ---------------------------------------------------------------------------------

export function drawPlaneIndicator(canvas, title, actualDeg, orderDeg, limitDeg, deadZoneDeg) {
  const ctx = context(canvas);
  const { width, height } = canvas;
  const top = 24;
  const bottom = height - 26;
  const x = width / 2;
  const y = (d) => top + (bottom - top) * (1 - (Math.max(-limitDeg, Math.min(limitDeg, d)) + limitDeg)
                                                 / (2 * limitDeg));
  ctx.fillStyle = COLORS.ink;
  ctx.font = "11px sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.fillText(title, x, 10);
  // the scale, with the limits in red
  ctx.strokeStyle = COLORS.ink;
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(x, top);
  ctx.lineTo(x, bottom);
  ctx.stroke();
  ctx.strokeStyle = COLORS.limit;
  ctx.lineWidth = 3;
  for (const d of [limitDeg, -limitDeg]) {
    ctx.beginPath();
    ctx.moveTo(x - 14, y(d));
    ctx.lineTo(x + 14, y(d));
    ctx.stroke();
  }
  ctx.fillStyle = COLORS.ink;
  ctx.font = "9px sans-serif";
  ctx.textAlign = "left";
  ctx.fillText(`+${fixed(limitDeg, 0)}°`, x + 16, y(limitDeg));
  ctx.fillText(`−${fixed(limitDeg, 0)}°`, x + 16, y(-limitDeg));
  ctx.fillText("0", x + 16, y(0));
  ctx.strokeStyle = COLORS.ink;
  ctx.lineWidth = 1;
  ctx.beginPath();
  ctx.moveTo(x - 8, y(0));
  ctx.lineTo(x + 8, y(0));
  ctx.stroke();
  // the dead zone about the actual angle: an order inside it does not move the plane
  ctx.fillStyle = COLORS.deadZone;
  ctx.fillRect(x - 10, y(actualDeg + deadZoneDeg), 20, Math.max(1, y(actualDeg - deadZoneDeg) - y(actualDeg + deadZoneDeg)));
  // order: outline triangle on the right; actual: filled triangle on the left
  const actualY = y(actualDeg);
  const orderY = y(orderDeg);
  ctx.strokeStyle = "#d4a000";
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(x + 3, orderY);
  ctx.lineTo(x + 15, orderY - 6);
  ctx.lineTo(x + 15, orderY + 6);
  ctx.closePath();
  ctx.stroke();
  ctx.fillStyle = COLORS.actual;
  ctx.beginPath();
  ctx.moveTo(x - 3, actualY);
  ctx.lineTo(x - 17, actualY - 7);
  ctx.lineTo(x - 17, actualY + 7);
  ctx.closePath();
  ctx.fill();
  ctx.fillStyle = COLORS.ink;
  ctx.font = "10px sans-serif";
  ctx.textAlign = "center";
  ctx.fillText(deg(actualDeg), x, height - 16);
  // an order beyond the limit (the 8080's D/A word can ask for more) is a saturated command: the plane
  // stops at the limit, the mark sits on it, and the label says so
  const saturated = Math.abs(orderDeg) > limitDeg;
  ctx.fillStyle = saturated ? COLORS.limit : "#8a6d00";
  ctx.fillText(saturated ? `SAT ${deg(orderDeg)}` : `order ${deg(orderDeg)}`, x, height - 5);
  setData(canvas, { actualYPx: actualY, orderYPx: orderY, saturated: String(saturated) });
}
