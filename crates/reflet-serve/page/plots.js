// The BRDF panel's plots on 2D canvases: the polar lobe in the plane of incidence (as `reflet brdf plot`
// draws it: light on the left at θi, the viewer sweeping θo from −90° to 90°), the lobe over the
// hemisphere as a turnable wire mesh, and the directional albedo with its furnace twin.

export const COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"];
const GRID = "#d0d0d0";
const TEXT = "#333";

/// Rec.709 luminance.
export const luminance = (c) => 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];

function clear(canvas) {
  const ctx = canvas.getContext("2d");
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.font = "11px sans-serif";
  return ctx;
}

function niceStep(range, n) {
  const raw = Math.max(range / n, 1e-30);
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return p * (m <= 1 ? 1 : m <= 2 ? 2 : m <= 5 ? 5 : 10);
}

const label = (v) => (v === 0 ? "0" : Math.abs(v) >= 1e4 || Math.abs(v) < 1e-3 ? v.toExponential(0) : String(Number(v.toPrecision(3))));

/// `curves`: [{ theta_o: [...], values: [...] (one number per θo), colour, dashed }].
export function polar(canvas, curves, thetaI, { log = false, decades = 4, quantity = "f·cos θo" } = {}) {
  const ctx = clear(canvas);
  const w = canvas.width, h = canvas.height;
  const r = Math.min(w / 2 - 30, h - 48);
  const cx = w / 2, cy = h - 28;
  let max = 0;
  for (const c of curves) for (const v of c.values) if (Number.isFinite(v)) max = Math.max(max, v);
  if (!(max > 0)) max = 1;
  let rings, frac;
  if (log) {
    const top = Math.pow(10, Math.ceil(Math.log10(max)));
    const bottom = top / Math.pow(10, decades);
    rings = Array.from({ length: decades }, (_, k) => top / Math.pow(10, k));
    frac = (v) => (v > bottom ? Math.min(1, Math.log10(v / bottom) / decades) : 0);
  } else {
    const step = niceStep(max, 4);
    const n = Math.max(1, Math.ceil(max / step - 1e-4));
    rings = Array.from({ length: n }, (_, k) => (k + 1) * step);
    const top = n * step;
    frac = (v) => Math.min(1, Math.max(0, v / top));
  }
  const at = (f, deg) => {
    const t = (deg * Math.PI) / 180;
    return [cx + f * r * Math.sin(t), cy - f * r * Math.cos(t)];
  };
  ctx.strokeStyle = GRID;
  ctx.fillStyle = TEXT;
  ctx.textAlign = "center";
  for (const v of rings) {
    ctx.beginPath();
    ctx.arc(cx, cy, frac(v) * r, Math.PI, 2 * Math.PI);
    ctx.stroke();
    ctx.fillText(label(v), cx + frac(v) * r, cy + 12);
  }
  for (let k = 0; k <= 12; k++) {
    const t = -90 + 15 * k;
    ctx.beginPath();
    ctx.moveTo(cx, cy);
    ctx.lineTo(...at(1, t));
    ctx.stroke();
    if (k % 2 === 0) ctx.fillText(`${Math.abs(t)}°`, ...at(1.07, t));
  }
  ctx.strokeStyle = "#000";
  ctx.beginPath();
  ctx.moveTo(cx - r, cy);
  ctx.lineTo(cx + r, cy);
  ctx.stroke();
  // The light and its mirror direction.
  ctx.setLineDash([5, 4]);
  ctx.strokeStyle = "#777";
  ctx.beginPath();
  ctx.moveTo(cx, cy);
  ctx.lineTo(...at(1, -thetaI));
  ctx.stroke();
  ctx.strokeStyle = "#bbb";
  ctx.beginPath();
  ctx.moveTo(cx, cy);
  ctx.lineTo(...at(1, thetaI));
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.fillStyle = "#777";
  ctx.textAlign = "left";
  ctx.fillText(`light θi = ${thetaI}°`, ...at(0.6, -thetaI).map((v, i) => v + (i ? -4 : 6)));
  for (const c of curves) {
    ctx.strokeStyle = c.colour;
    ctx.lineWidth = 2;
    ctx.setLineDash(c.dashed ? [6, 4] : []);
    ctx.beginPath();
    c.values.forEach((v, i) => {
      const p = at(frac(Number.isFinite(v) ? v : 0), c.theta_o[i]);
      if (i === 0) ctx.moveTo(...p);
      else ctx.lineTo(...p);
    });
    ctx.stroke();
    ctx.lineWidth = 1;
    ctx.setLineDash([]);
  }
  ctx.fillStyle = TEXT;
  ctx.textAlign = "left";
  ctx.fillText(`${quantity} (sr⁻¹)${log ? `, log, ${decades} decades` : ""}`, 6, 14);
  legend(ctx, curves, w);
  return { max, peak: curves.map((c) => Math.max(...c.values.filter(Number.isFinite))) };
}

function legend(ctx, curves, w) {
  let y = 14;
  ctx.textAlign = "right";
  for (const c of curves) {
    if (!c.label) continue;
    ctx.fillStyle = c.colour;
    ctx.fillText(c.label, w - 8, y);
    y += 14;
  }
}

/// The hemisphere lobe: `grids` [{ values: (n_theta + 1) × n_phi numbers, colour }], seen from a camera
/// at (yaw, pitch); the light's direction drawn as a dashed line.
export function lobe3d(canvas, grids, nTheta, nPhi, thetaI, yaw, pitch) {
  const ctx = clear(canvas);
  const w = canvas.width, h = canvas.height;
  let max = 0;
  for (const g of grids) for (const v of g.values) if (Number.isFinite(v)) max = Math.max(max, v);
  if (!(max > 0)) max = 1;
  const s = (0.42 * Math.min(w, h)) / max;
  const [cy, sy, cp, sp] = [Math.cos(yaw), Math.sin(yaw), Math.cos(pitch), Math.sin(pitch)];
  // World: z the normal (up on screen); rotate about z by yaw, tilt by pitch.
  const project = (x, y, z) => {
    const x1 = cy * x - sy * y, y1 = sy * x + cy * y;
    const y2 = cp * y1 - sp * z, z2 = sp * y1 + cp * z;
    return [w / 2 + s * x1, h * 0.72 - s * z2, y2];
  };
  const dir = (tDeg, pDeg) => {
    const t = (tDeg * Math.PI) / 180, p = (pDeg * Math.PI) / 180;
    return [Math.sin(t) * Math.cos(p), Math.sin(t) * Math.sin(p), Math.cos(t)];
  };
  // The surface: a disc of the largest value's radius.
  ctx.strokeStyle = GRID;
  ctx.beginPath();
  for (let k = 0; k <= 64; k++) {
    const a = (2 * Math.PI * k) / 64;
    const p = project(max * Math.cos(a), max * Math.sin(a), 0);
    if (k === 0) ctx.moveTo(p[0], p[1]);
    else ctx.lineTo(p[0], p[1]);
  }
  ctx.stroke();
  const n = project(0, 0, max);
  const o = project(0, 0, 0);
  ctx.beginPath();
  ctx.moveTo(o[0], o[1]);
  ctx.lineTo(n[0], n[1]);
  ctx.stroke();
  ctx.setLineDash([5, 4]);
  ctx.strokeStyle = "#777";
  const l = dir(thetaI, 180).map((v) => v * max);
  const lp = project(...l);
  ctx.beginPath();
  ctx.moveTo(o[0], o[1]);
  ctx.lineTo(lp[0], lp[1]);
  ctx.stroke();
  ctx.setLineDash([]);
  for (const g of grids) {
    const point = (j, k) => {
      const v = g.values[j * nPhi + (k % nPhi)];
      const d = dir((90 * j) / nTheta, (360 * k) / nPhi);
      const r = Number.isFinite(v) ? v : 0;
      return project(d[0] * r, d[1] * r, d[2] * r);
    };
    ctx.strokeStyle = g.colour;
    ctx.globalAlpha = 0.75;
    for (let j = 0; j <= nTheta; j++) {
      ctx.beginPath();
      for (let k = 0; k <= nPhi; k++) {
        const p = point(j, k);
        if (k === 0) ctx.moveTo(p[0], p[1]);
        else ctx.lineTo(p[0], p[1]);
      }
      ctx.stroke();
    }
    for (let k = 0; k < nPhi; k += 2) {
      ctx.beginPath();
      for (let j = 0; j <= nTheta; j++) {
        const p = point(j, k);
        if (j === 0) ctx.moveTo(p[0], p[1]);
        else ctx.lineTo(p[0], p[1]);
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }
  ctx.fillStyle = TEXT;
  ctx.fillText(`max ${label(max)} sr⁻¹`, 6, 14);
}

/// Albedo curves: `series` [{ theta_o, mean: [...], err: [...], colour, dashed, label }].
export function albedoPlot(canvas, series) {
  const ctx = clear(canvas);
  const w = canvas.width, h = canvas.height;
  const left = 40, right = 10, top = 10, bottom = 28;
  let ymax = 1;
  for (const s of series) s.mean.forEach((m, i) => Number.isFinite(m) && (ymax = Math.max(ymax, m + 3 * s.err[i])));
  ymax = Math.ceil(ymax * 1.08 * 10) / 10;
  const X = (t) => left + ((w - left - right) * t) / 90;
  const Y = (v) => h - bottom - ((h - top - bottom) * v) / ymax;
  ctx.strokeStyle = GRID;
  ctx.fillStyle = TEXT;
  ctx.textAlign = "center";
  for (let t = 0; t <= 90; t += 15) {
    ctx.beginPath();
    ctx.moveTo(X(t), Y(0));
    ctx.lineTo(X(t), Y(ymax));
    ctx.stroke();
    ctx.fillText(`${t}°`, X(t), h - bottom + 13);
  }
  ctx.fillText("θo", w / 2, h - 3);
  ctx.textAlign = "right";
  const step = niceStep(ymax, 5);
  for (let v = 0; v <= ymax + 1e-9; v += step) {
    ctx.beginPath();
    ctx.moveTo(X(0), Y(v));
    ctx.lineTo(X(90), Y(v));
    ctx.stroke();
    ctx.fillText(label(Number(v.toFixed(6))), left - 4, Y(v) + 4);
  }
  ctx.strokeStyle = "#000";
  ctx.beginPath();
  ctx.moveTo(X(0), Y(1));
  ctx.lineTo(X(90), Y(1));
  ctx.stroke();
  for (const s of series) {
    ctx.fillStyle = s.colour;
    ctx.globalAlpha = 0.2;
    ctx.beginPath();
    s.theta_o.forEach((t, i) => ctx.lineTo(X(t), Y(s.mean[i] + 3 * s.err[i])));
    for (let i = s.theta_o.length - 1; i >= 0; i--) ctx.lineTo(X(s.theta_o[i]), Y(s.mean[i] - 3 * s.err[i]));
    ctx.fill();
    ctx.globalAlpha = 1;
    ctx.strokeStyle = s.colour;
    ctx.lineWidth = 2;
    ctx.setLineDash(s.dashed ? [6, 4] : []);
    ctx.beginPath();
    s.theta_o.forEach((t, i) => (i ? ctx.lineTo(X(t), Y(s.mean[i])) : ctx.moveTo(X(t), Y(s.mean[i]))));
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.lineWidth = 1;
  }
  ctx.font = "11px sans-serif";
  let y = top + 12;
  ctx.textAlign = "right";
  for (const s of series) {
    if (!s.label) continue;
    ctx.fillStyle = s.colour;
    ctx.fillText(s.label, w - right - 4, y);
    y += 13;
  }
}
