// Speed: a centre-zero speedometer over ±max_speed_m_s of `hello` (reverse on the left).
// The needle is the measured speed, the amber marker the commanded v_F in force.

import { COLORS, angleOf, face, fmt, label, marker, needle, ticks, niceStep } from "../draw.js";
import { mountInstrument } from "../instrument.js";
import { DEFAULT_LIMITS } from "../protocol.js";

/** @type {import("../panel.js").Mount} */
export function mountSpeed(container, context) {
  mountInstrument(container, context, {
    title: "Speed",
    values: (t) => ({ speedMS: t?.speed_m_s ?? null, cmdSpeedMS: t?.cmd_speed_m_s ?? null }),
    readout: (v) => `${fmt(v.speedMS, 2)} m/s · cmd ${fmt(v.cmdSpeedMS, 2)} m/s`,
    draw(ctx, w, hgt, v, state) {
      const max = (state.hello?.limits ?? DEFAULT_LIMITS).max_speed_m_s;
      const major = niceStep(2 * max, 4);
      const top = Math.max(major, Math.ceil(max / major - 1e-9) * major);
      const r = Math.min(w, hgt) / 2 - 4;
      const cx = w / 2;
      const cy = hgt / 2;
      face(ctx, cx, cy, r);
      const s = { cx, cy, r, from: (5 * Math.PI) / 6, to: (13 * Math.PI) / 6, min: -top, max: top };
      ticks(ctx, s, major, major / 5, (x) => (Math.abs(x) < 1e-9 ? "0" : x.toFixed(major < 1 ? 1 : 0)));
      label(ctx, "m/s", cx, cy + r * 0.35, r * 0.14, COLORS.label);
      if (v.speedMS !== null) {
        label(ctx, `${fmt(v.speedMS * 3.6, 1)} km/h`, cx, cy + r * 0.6, r * 0.12, COLORS.text);
      }
      if (v.cmdSpeedMS !== null) marker(ctx, s, v.cmdSpeedMS, COLORS.command);
      if (v.speedMS !== null) needle(ctx, cx, cy, r * 0.82, angleOf(s, v.speedMS), COLORS.measured);
    },
  });
}
