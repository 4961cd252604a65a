// A strip chart of the estimators' position errors against the truth (the distance
// between each estimate and the simulator's true position, m) over the last WINDOW_S
// seconds of runtime time: odometry and `ekf`. Without a truth (a real vehicle) it says so.

import { COLORS, animate, fmt, niceStep } from "../draw.js";
import { h, heading, setData } from "../panel.js";

const WINDOW_S = 60;
const SAMPLE_S = 0.1;
const SERIES = /** @type {const} */ (["odometry", "ekf"]);

/** @type {import("../panel.js").Mount} */
export function mountChart(container, context) {
  const { store } = context;
  const canvas = h("canvas", { class: "chart", role: "img", "aria-label": "position errors against the truth" });
  const readout = h("output", { class: "readout" });
  container.append(heading("Position error vs truth"), canvas, readout);

  /** @type {{ t: number, odometry: number | null, ekf: number | null }[]} */
  let samples = [];
  let hasTruth = false;

  const schedule = animate(canvas, (ctx, w, hgt) => {
    const left = 44;
    const right = 18;
    const top = 8;
    const bottom = 20;
    const pw = w - left - right;
    const ph = hgt - top - bottom;
    const last = samples.length ? samples[samples.length - 1] : null;
    const tEnd = last ? Math.max(last.t, WINDOW_S) : WINDOW_S;
    const tStart = tEnd - WINDOW_S;
    let peak = 0.05;
    for (const s of samples) for (const name of SERIES) peak = Math.max(peak, s[name] ?? 0);
    const step = niceStep(peak * 1.1, 4);
    const yMax = Math.ceil((peak * 1.1) / step) * step;
    /** @param {number} t */
    const px = (t) => left + ((t - tStart) / WINDOW_S) * pw;
    /** @param {number} e */
    const py = (e) => top + ph - (e / yMax) * ph;

    ctx.font = "11px system-ui, sans-serif";
    ctx.strokeStyle = COLORS.grid;
    ctx.fillStyle = COLORS.label;
    ctx.lineWidth = 1;
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    for (let e = 0; e <= yMax + 1e-9; e += step) {
      ctx.beginPath();
      ctx.moveTo(left, Math.round(py(e)) + 0.5);
      ctx.lineTo(w - right, Math.round(py(e)) + 0.5);
      ctx.stroke();
      ctx.fillText(`${fmt(e, step < 0.1 ? 2 : 1)} m`, left - 4, py(e));
    }
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    for (let t = Math.ceil(tStart / 10) * 10; t <= tEnd; t += 10) {
      ctx.fillText(`${t.toFixed(0)} s`, px(t), top + ph + 4);
    }
    if (!hasTruth) {
      ctx.fillStyle = COLORS.label;
      ctx.textBaseline = "middle";
      ctx.fillText("no ground truth", left + pw / 2, top + ph / 2);
    }
    for (const name of SERIES) {
      ctx.beginPath();
      let pen = false;
      for (const s of samples) {
        const e = s[name];
        if (e === null) {
          pen = false;
          continue;
        }
        if (pen) ctx.lineTo(px(s.t), py(e));
        else ctx.moveTo(px(s.t), py(e));
        pen = true;
      }
      ctx.strokeStyle = COLORS[name];
      ctx.lineWidth = 1.5;
      ctx.stroke();
    }
    const text = `odometry ${fmt(last?.odometry, 3)} m · ekf ${fmt(last?.ekf, 3)} m`;
    if (readout.textContent !== text) readout.textContent = text;
    setData(container, { odometryErrorM: last?.odometry, ekfErrorM: last?.ekf, samples: samples.length });
  });

  store.subscribe((s, changed) => {
    if (!changed.has("telemetry") || s.telemetry === null) return;
    const t = s.telemetry;
    const last = samples.length ? samples[samples.length - 1] : null;
    if (last && t.t_s < last.t - 0.5) samples = [];
    else if (last && t.t_s - last.t < SAMPLE_S) return;
    const truth = t.pose?.truth ?? null;
    hasTruth = truth !== null;
    /** @param {import("../protocol.js").Pose | null | undefined} p */
    const error = (p) => (truth && p ? Math.hypot(p.x - truth.x, p.y - truth.y) : null);
    samples.push({ t: t.t_s, odometry: error(t.pose?.odometry), ekf: error(t.pose?.ekf) });
    while (samples.length > 0 && samples[0].t < t.t_s - WINDOW_S) samples.shift();
    schedule();
  });
}
