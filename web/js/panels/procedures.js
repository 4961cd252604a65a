// The control centre: one button per procedure the vehicle offers (`hello.procedures`):
// manual driving, the scripted test runs, a stop; and a controlled stop of the running
// one, which is highlighted. Only the driver launches, with the vehicle at rest (the
// commander brakes first: see commander.js); the server refuses anything else.

import { h, heading, setData } from "../panel.js";

/** @type {import("../store.js").Key[]} */
const WATCHED = ["telemetry", "role", "link", "hello", "launching"];

/** @type {import("../panel.js").Mount} */
export function mountProcedures(container, context) {
  const { store, commander } = context;
  const list = h("div", { class: "procedures" });
  const hint = h("p", { class: "hint" });
  const stop = h("button", { type: "button", class: "small", title: "a controlled stop of the running procedure" }, [
    "controlled stop",
  ]);
  stop.addEventListener("click", () => commander.stopProcedure());
  const title = heading("Procedures");
  title.append(stop);
  container.append(title, list, hint);
  /** @type {Map<string, HTMLButtonElement>} */
  const buttons = new Map();
  /** @type {readonly string[] | null} */
  let names = null;
  store.subscribe((s, changed) => {
    if (changed.has("hello") && s.hello !== null && s.hello.procedures !== names) {
      names = s.hello.procedures;
      buttons.clear();
      list.replaceChildren();
      for (const name of names) {
        const button = h("button", { type: "button", "data-procedure": name }, [name]);
        button.addEventListener("click", () => commander.procedure(name));
        buttons.set(name, button);
        list.append(button);
      }
    }
    if (!WATCHED.some((k) => changed.has(k))) return;
    const enabled = s.link === "up" && s.role === "driver" && s.launching === null;
    const running = s.telemetry?.procedure ?? null;
    stop.disabled = !enabled;
    for (const [name, button] of buttons) {
      button.disabled = !enabled;
      button.classList.toggle("running", name === running);
    }
    const text =
      s.launching !== null
        ? `starting ${s.launching}: braking first…`
        : enabled
          ? "the vehicle must be at rest"
          : "take control to launch a procedure";
    if (hint.textContent !== text) hint.textContent = text;
    setData(container, { running, launching: s.launching });
  });
}
