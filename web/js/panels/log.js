// The log: runtime events (exceptions with their type, procedure changes, steps, refusals,
// clamped commands, e-stop resets, control changes), the server's errors and the link's
// ups and downs, newest first, at most MAX_ROWS kept on screen.

import { h, heading } from "../panel.js";

const MAX_ROWS = 200;

/** @type {import("../panel.js").Mount} */
export function mountLog(container, context) {
  const list = h("ol", { class: "log", "aria-live": "polite", reversed: "" });
  const clear = h("button", { type: "button", class: "small" }, ["clear"]);
  clear.addEventListener("click", () => list.replaceChildren());
  const title = heading("Events");
  title.append(clear);
  container.append(title, list);
  context.store.onLog((entry) => {
    const when = entry.t_s === null ? new Date(entry.at).toLocaleTimeString() : `t ${entry.t_s.toFixed(2)} s`;
    const row = h("li", { class: `log-${entry.level}`, "data-kind": entry.kind }, [
      h("span", { class: "when" }, [when]),
      h("span", { class: "what" }, [entry.text]),
    ]);
    list.prepend(row);
    while (list.childElementCount > MAX_ROWS) list.lastElementChild?.remove();
  });
}
