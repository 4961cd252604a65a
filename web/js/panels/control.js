// Taking and releasing control: the driver token (prefilled from the page address's
// fragment, `#token=…`), "take control" / "release", and the reset of a latched e-stop,
// which only the driver may do.

import { h, heading, setData } from "../panel.js";

/** The token in the page address's fragment, if any. */
function tokenFromFragment() {
  const params = new URLSearchParams(location.hash.replace(/^#/, ""));
  return params.get("token") ?? "";
}

/** @type {import("../panel.js").Mount} */
export function mountControl(container, context) {
  const { store, commander } = context;
  const token = h("input", {
    type: "password",
    class: "token",
    autocomplete: "off",
    spellcheck: "false",
    placeholder: "driver token",
    "aria-label": "driver token",
  });
  token.value = tokenFromFragment();
  window.addEventListener("hashchange", () => {
    const t = tokenFromFragment();
    if (t) token.value = t;
  });
  const take = h("button", { type: "button", class: "take" }, ["Take control"]);
  const reset = h("button", { type: "button", class: "reset" }, ["Reset e-stop"]);
  const form = h("form", { class: "control-form" }, [token, take, reset]);
  container.append(heading("Control"), form);
  take.addEventListener("click", () => {
    if (store.state.role === "driver") commander.releaseControl();
    else commander.takeControl(token.value.trim());
  });
  // Enter in the token field (the form's one field) takes control.
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    if (store.state.role !== "driver" && store.state.link === "up") commander.takeControl(token.value.trim());
  });
  reset.addEventListener("click", () => commander.reset(token.value.trim()));

  store.subscribe((s, changed) => {
    if (!changed.has("role") && !changed.has("link") && !changed.has("telemetry")) return;
    const up = s.link === "up";
    const driver = s.role === "driver";
    const latched = s.telemetry?.estop ?? false;
    const takeText = driver ? "Release" : "Take control";
    if (take.textContent !== takeText) take.textContent = takeText;
    take.classList.toggle("active", driver);
    take.disabled = !up;
    reset.disabled = !(up && driver && latched);
    reset.title = driver ? "" : "only the driver can reset the e-stop";
    setData(container, { role: s.role });
  });
}
