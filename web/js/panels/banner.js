// The link-down banner across the page: impossible to miss while the dashboard shows
// stale numbers, with a button to dial again now. It also marks the page
// (`data-link` on <body>) so the style sheet can grey the stale panels.

import { h } from "../panel.js";

/** @type {import("../panel.js").Mount} */
export function mountBanner(container, context) {
  const { store, link } = context;
  const text = h("span", { class: "banner-text" });
  const retry = h("button", { type: "button" }, ["Reconnect now"]);
  retry.addEventListener("click", () => link.retryNow());
  container.classList.add("banner");
  container.setAttribute("role", "alert");
  container.append(text, retry);
  const render = () => {
    const s = store.state;
    document.body.dataset.link = s.link;
    container.hidden = s.link === "up";
    const wait = s.retryAt === null ? 0 : Math.max(0, (s.retryAt - Date.now()) / 1000);
    const message =
      s.link === "connecting"
        ? s.hello === null
          ? "Connecting to the vehicle…"
          : "LINK DOWN — reconnecting… (not driving)"
        : `LINK DOWN — no contact with the vehicle; retry in ${wait.toFixed(1)} s (not driving)`;
    if (text.textContent !== message) text.textContent = message;
    retry.hidden = s.link !== "down";
  };
  store.subscribe((_s, changed) => {
    if (changed.has("link") || changed.has("retryAt")) render();
  });
  setInterval(() => {
    if (store.state.link !== "up") render();
  }, 200);
}
