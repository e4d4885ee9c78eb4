// Scrolling trend plots of the thesis's Figs. 8-11 quantities: depth (with ordered depth), pitch and
// both planes (actual and order) over the last TREND_WINDOW_S of simulated time.

import { fixed } from "./format.js";

export const TREND_WINDOW_S = 300;

const MARGIN = { left: 46, right: 8, top: 16, bottom: 16 };
const STYLE = { axis: "#5b6b7b", grid: "#e3e8ee", main: "#1565c0", order: "#d4a000", limit: "#c62828" };

// What each plot shows; `range` gives its y range from the samples in view.
export const TRENDS = {
  depth: {
    title: "depth (ft, deeper is lower)", unit: " ft", invert: true,
    main: (s) => s.depth_ft, order: (s) => s.ordered_depth_ft,
    range: (lo, hi) => padded(lo, hi, 20),
  },
  pitch: {
    title: "pitch (deg, bow up +)", unit: "°",
    main: (s) => s.pitch_deg, order: (s) => s.ordered_pitch_deg,
    range: (lo, hi) => symmetric(lo, hi, 5),
  },
  stern: {
    title: "stern plane (deg): actual, order dashed", unit: "°", limits: true,
    main: (s) => s.stern_plane_deg, order: (s) => s.stern_order_deg,
  },
  bow: {
    title: "bow plane (deg): actual, order dashed", unit: "°", limits: true,
    main: (s) => s.bow_plane_deg, order: (s) => s.bow_order_deg,
  },
};

function padded(lo, hi, minSpan) {
  const mid = (lo + hi) / 2;
  const half = Math.max((hi - lo) * 0.55, minSpan / 2);
  return [mid - half, mid + half];
}

function symmetric(lo, hi, minHalf) {
  const half = Math.max(Math.abs(lo), Math.abs(hi), minHalf) * 1.1;
  return [-half, half];
}

function niceStep(span, count) {
  const raw = span / count;
  const power = 10 ** Math.floor(Math.log10(raw));
  return [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
}

export function drawTrend(canvas, spec, history, limitDeg) {
  const ctx = canvas.getContext("2d");
  const { width, height } = canvas;
  ctx.reset();    // cleared, and the state (alignment, dashes) back to its defaults
  const last = history.length ? history[history.length - 1].t_s : 0;
  const t1 = Math.max(last, TREND_WINDOW_S);
  const t0 = t1 - TREND_WINDOW_S;
  const shown = history.filter((s) => s.t_s >= t0);
  let lo = Infinity;
  let hi = -Infinity;
  for (const s of shown) {
    for (const v of [spec.main(s), spec.order(s)]) {
      if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
  }
  if (!Number.isFinite(lo)) { lo = 0; hi = 0; }
  const [y0, y1] = spec.limits ? [-limitDeg * 1.08, limitDeg * 1.08] : spec.range(lo, hi);
  const plotW = width - MARGIN.left - MARGIN.right;
  const plotH = height - MARGIN.top - MARGIN.bottom;
  const x = (t) => MARGIN.left + (t - t0) / TREND_WINDOW_S * plotW;
  const y = (v) => {
    const f = (v - y0) / (y1 - y0);
    return MARGIN.top + (spec.invert ? f : 1 - f) * plotH;
  };

  ctx.font = "10px sans-serif";
  ctx.fillStyle = STYLE.axis;
  ctx.textBaseline = "middle";
  ctx.textAlign = "left";
  ctx.fillText(spec.title, MARGIN.left, 7);
  // grid and labels
  ctx.lineWidth = 1;
  const step = spec.limits ? Math.max(10, niceStep(y1 - y0, 4)) : niceStep(y1 - y0, 4);
  ctx.textAlign = "right";
  for (let v = Math.ceil(y0 / step) * step; v <= y1; v += step) {
    ctx.strokeStyle = STYLE.grid;
    ctx.beginPath();
    ctx.moveTo(MARGIN.left, y(v));
    ctx.lineTo(width - MARGIN.right, y(v));
    ctx.stroke();
    ctx.fillText(`${fixed(v, step < 1 ? 1 : 0)}${spec.unit}`, MARGIN.left - 4, y(v));
  }
  ctx.textAlign = "center";
  for (let t = Math.ceil(t0 / 60) * 60; t <= t1; t += 60) {
    ctx.strokeStyle = STYLE.grid;
    ctx.beginPath();
    ctx.moveTo(x(t), MARGIN.top);
    ctx.lineTo(x(t), height - MARGIN.bottom);
    ctx.stroke();
    ctx.fillText(`${t} s`, x(t), height - 7);
  }
  if (spec.limits) {
    ctx.strokeStyle = STYLE.limit;
    for (const v of [limitDeg, -limitDeg]) {
      ctx.beginPath();
      ctx.moveTo(MARGIN.left, y(v));
      ctx.lineTo(width - MARGIN.right, y(v));
      ctx.stroke();
    }
  }
  ctx.strokeStyle = STYLE.axis;
  ctx.strokeRect(MARGIN.left, MARGIN.top, plotW, plotH);

  ctx.save();
  ctx.beginPath();
  ctx.rect(MARGIN.left, MARGIN.top, plotW, plotH);
  ctx.clip();   // an order beyond the limits would otherwise run over the labels
  const line = (value, color, dash) => {
    ctx.strokeStyle = color;
    ctx.setLineDash(dash);
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    shown.forEach((s, i) => (i ? ctx.lineTo(x(s.t_s), y(value(s))) : ctx.moveTo(x(s.t_s), y(value(s)))));
    ctx.stroke();
    ctx.setLineDash([]);
  };
  line(spec.order, STYLE.order, [6, 4]);
  line(spec.main, STYLE.main, []);
  ctx.restore();
  const end = shown[shown.length - 1];
  canvas.dataset.samples = String(shown.length);
  canvas.dataset.lastYPx = end ? y(spec.main(end)).toFixed(2) : "";
  canvas.dataset.windowStartS = t0.toFixed(1);
}
