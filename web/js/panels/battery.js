// Battery voltage: a gauge over the pack's range (46 V empty, 51 V full for the Cycab's
// four lead-acid blocks) with the low zone below 47 V, where the runtime raises
// `battery_low`.

import { COLORS, angleOf, face, fmt, label, needle, ticks, zone } from "../draw.js";
import { mountInstrument } from "../instrument.js";

const EMPTY_V = 46;
const FULL_V = 51;
const LOW_V = 47;
const SCALE_MIN = 44;
const SCALE_MAX = 52;

/** @type {import("../panel.js").Mount} */
export function mountBattery(container, context) {
  mountInstrument(container, context, {
    title: "Battery",
    digits: 2,
    values: (t) => ({ batteryV: t?.battery_v ?? null }),
    readout: (v) => {
      if (v.batteryV === null) return "— V";
      const low = v.batteryV < LOW_V ? " · LOW" : "";
      return `${fmt(v.batteryV, 2)} V${low}`;
    },
    draw(ctx, w, hgt, v) {
      const r = Math.min(w, hgt) / 2 - 4;
      const cx = w / 2;
      const cy = hgt / 2;
      face(ctx, cx, cy, r);
      const s = { cx, cy, r, from: (5 * Math.PI) / 6, to: (13 * Math.PI) / 6, min: SCALE_MIN, max: SCALE_MAX };
      zone(ctx, s, SCALE_MIN, LOW_V, COLORS.low);
      zone(ctx, s, LOW_V, FULL_V, COLORS.ok);
      ticks(ctx, s, 2, 0.5, (x) => x.toFixed(0));
      label(ctx, "V", cx, cy + r * 0.35, r * 0.16, COLORS.label);
      label(ctx, `${EMPTY_V}–${FULL_V} V pack`, cx, cy + r * 0.62, r * 0.1, COLORS.label);
      if (v.batteryV !== null) {
        const low = v.batteryV < LOW_V;
        needle(ctx, cx, cy, r * 0.82, angleOf(s, v.batteryV), low ? COLORS.low : COLORS.measured);
      }
    },
  });
}
