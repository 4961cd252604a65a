// Steering direction: a wheel-angle dial. The needle is the measured φ, the amber
// marker the command in force; φ > 0 (a left turn) swings to the left. The scale spans
// ±max_steer_rad of `hello`, magnified; the tyre in the middle is turned by the true angle.

import { COLORS, angleOf, deg, face, fmt, label, marker, needle, ticks, zone, niceStep } from "../draw.js";
import { mountInstrument } from "../instrument.js";
import { DEFAULT_LIMITS } from "../protocol.js";

/** @type {import("../panel.js").Mount} */
export function mountSteering(container, context) {
  mountInstrument(container, context, {
    title: "Steering φ",
    values: (t) => ({ steerRad: t?.steer_rad ?? null, cmdSteerRad: t?.cmd_steer_rad ?? null }),
    readout: (v) =>
      `φ ${fmt(v.steerRad === null ? null : deg(v.steerRad), 1)}° · cmd ${fmt(
        v.cmdSteerRad === null ? null : deg(v.cmdSteerRad),
        1,
      )}°`,
    draw(ctx, w, hgt, v, state) {
      const maxDeg = deg((state.hello?.limits ?? DEFAULT_LIMITS).max_steer_rad);
      const r = Math.min(w, hgt) / 2 - 4;
      const cx = w / 2;
      const cy = hgt / 2;
      face(ctx, cx, cy, r);
      // Left (positive φ) on the left: +max at the far left, −max at the far right.
      const s = { cx, cy, r, from: -Math.PI / 2 + (2 * Math.PI) / 3, to: -Math.PI / 2 - (2 * Math.PI) / 3, min: -maxDeg, max: maxDeg };
      const major = niceStep(2 * maxDeg, 4);
      zone(ctx, s, -maxDeg, -maxDeg * 0.9, COLORS.low);
      zone(ctx, s, maxDeg * 0.9, maxDeg, COLORS.low);
      ticks(ctx, s, major, major / 5, (x) => `${Math.abs(x).toFixed(0)}`);
      label(ctx, "L", cx - r * 0.35, cy + r * 0.55, r * 0.14, COLORS.label);
      label(ctx, "R", cx + r * 0.35, cy + r * 0.55, r * 0.14, COLORS.label);
      if (v.steerRad !== null) {
        // The tyre, seen from above, turned by φ itself.
        ctx.save();
        ctx.translate(cx, cy + r * 0.55);
        ctx.rotate(-v.steerRad);
        ctx.fillStyle = "#59636e";
        ctx.fillRect(-r * 0.05, -r * 0.13, r * 0.1, r * 0.26);
        ctx.restore();
      }
      if (v.cmdSteerRad !== null) marker(ctx, s, deg(v.cmdSteerRad), COLORS.command);
      if (v.steerRad !== null) needle(ctx, cx, cy, r * 0.82, angleOf(s, deg(v.steerRad)), COLORS.measured);
    },
  });
}
