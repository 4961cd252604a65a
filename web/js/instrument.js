// The frame of a round instrument: a title, a canvas and a text readout that says what the
// needle shows. The values shown are also written as `data-*` attributes on the panel, at
// every telemetry message; the canvas is redrawn only when they change visibly.

import { animate, keyOf } from "./draw.js";
import { h, heading, setData } from "./panel.js";

/**
 * @typedef {import("./store.js").State} State
 * @typedef {import("./protocol.js").Telemetry} Telemetry
 * @typedef {Record<string, number | null>} Values
 * @typedef {{
 *   title: string,
 *   values: (t: Telemetry | null, state: State) => Values,
 *   readout: (values: Values) => string,
 *   draw: (ctx: CanvasRenderingContext2D, w: number, h: number, values: Values, state: State) => void,
 *   digits?: number,
 * }} Instrument `digits`: the decimals of a value that show on the dial (default 3)
 */

/**
 * @param {HTMLElement} container
 * @param {import("./panel.js").PanelContext} context
 * @param {Instrument} spec
 */
export function mountInstrument(container, context, spec) {
  const canvas = h("canvas", { class: "dial", role: "img", "aria-label": spec.title });
  const readout = h("output", { class: "readout", "aria-live": "off" });
  container.classList.add("instrument");
  container.append(heading(spec.title), canvas, readout);
  /** @type {Values} */
  let values = spec.values(null, context.store.state);
  const schedule = animate(
    canvas,
    (ctx, w, hgt) => spec.draw(ctx, w, hgt, values, context.store.state),
    () => {
      const limits = context.store.state.hello?.limits;
      return keyOf([...Object.values(values), limits?.max_speed_m_s, limits?.max_steer_rad], spec.digits ?? 3);
    },
  );
  context.store.subscribe((state, changed) => {
    if (!changed.has("telemetry") && !changed.has("hello")) return;
    values = spec.values(state.telemetry, state);
    setData(container, values);
    const text = spec.readout(values);
    if (readout.textContent !== text) {
      readout.textContent = text;
      canvas.setAttribute("aria-label", `${spec.title}: ${text}`);
    }
    schedule();
  });
}
