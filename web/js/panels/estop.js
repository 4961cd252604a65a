// The e-stop: one large red button at a fixed place on the screen, always visible, and
// the Space bar. Any client may stop the vehicle; the stop latches until the driver
// resets it (see the control panel). The button says when the stop is latched.

import { h, setData } from "../panel.js";

/** @type {import("../panel.js").Mount} */
export function mountEstop(container, context) {
  const { store, commander } = context;
  const button = h("button", { class: "estop", type: "button", "aria-keyshortcuts": "Space" }, [
    h("span", { class: "estop-label" }, ["STOP"]),
    h("span", { class: "estop-state" }, ["e-stop (Space)"]),
  ]);
  container.append(button);
  const state = /** @type {HTMLElement} */ (button.querySelector(".estop-state"));
  button.addEventListener("click", () => commander.estop());
  /** @param {KeyboardEvent} ev */
  const isStopKey = (ev) =>
    ev.code === "Space" && !(ev.target instanceof HTMLInputElement || ev.target instanceof HTMLTextAreaElement);
  window.addEventListener("keydown", (ev) => {
    if (!isStopKey(ev)) return;
    ev.preventDefault();
    if (!ev.repeat) commander.estop();
  });
  // A focused button clicks on Space's key-up: "Release" must not be pressed by an e-stop.
  window.addEventListener("keyup", (ev) => {
    if (isStopKey(ev)) ev.preventDefault();
  });
  store.subscribe((s, changed) => {
    if (!changed.has("telemetry") && !changed.has("link")) return;
    const latched = s.telemetry?.estop ?? false;
    button.classList.toggle("latched", latched);
    setData(container, { latched });
    const text = latched ? "LATCHED — driver resets" : "e-stop (Space)";
    if (state.textContent !== text) state.textContent = text;
  });
}
