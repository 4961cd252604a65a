// Compass heading: a rose with the map's axes (north up is the map's +y, east its +x),
// the needle along the heading θ (counter-clockwise from east, as on the map). The
// compass reads nothing until its first sample: the rose then says so.

import { COLORS, deg, face, fmt, label, needle } from "../draw.js";
import { mountInstrument } from "../instrument.js";

/** @type {import("../panel.js").Mount} */
export function mountCompass(container, context) {
  mountInstrument(container, context, {
    title: "Compass θ",
    values: (t) => ({ compassRad: t?.compass_rad ?? null }),
    readout: (v) => (v.compassRad === null ? "θ — (no reading)" : `θ ${fmt(deg(v.compassRad), 1)}°`),
    draw(ctx, w, hgt, v) {
      const r = Math.min(w, hgt) / 2 - 4;
      const cx = w / 2;
      const cy = hgt / 2;
      face(ctx, cx, cy, r);
      ctx.strokeStyle = COLORS.tick;
      for (let d = 0; d < 360; d += 10) {
        const a = (-d * Math.PI) / 180;
        const r0 = r * (d % 30 === 0 ? 0.78 : 0.84);
        ctx.beginPath();
        ctx.moveTo(cx + r0 * Math.cos(a), cy + r0 * Math.sin(a));
        ctx.lineTo(cx + r * 0.92 * Math.cos(a), cy + r * 0.92 * Math.sin(a));
        ctx.lineWidth = d % 90 === 0 ? 2.5 : 1;
        ctx.stroke();
      }
      const size = r * 0.17;
      label(ctx, "N", cx, cy - r * 0.63, size, COLORS.low);
      label(ctx, "E", cx + r * 0.63, cy, size, COLORS.label);
      label(ctx, "S", cx, cy + r * 0.63, size, COLORS.label);
      label(ctx, "W", cx - r * 0.63, cy, size, COLORS.label);
      if (v.compassRad === null) {
        label(ctx, "no reading", cx, cy + r * 0.3, r * 0.12, COLORS.label);
        return;
      }
      needle(ctx, cx, cy, r * 0.8, -v.compassRad, COLORS.measured, 4);
      needle(ctx, cx, cy, r * 0.35, -v.compassRad + Math.PI, COLORS.rim, 4);
    },
  });
}
