// The status line: the link (up, connecting, down), this page's role, whether someone
// drives, the latency (a drive command's round trip to the telemetry that reports it
// applied, for the driver; the age of the latest telemetry for everyone), the telemetry
// rate, what the actuators do, the running procedure and its step, the tick's jitter.

import { fmt } from "../draw.js";
import { h, setData } from "../panel.js";

/**
 * @param {string} name
 * @param {string} title
 */
function field(name, title) {
  const value = h("span", { class: "value", "data-field": name });
  return { node: h("span", { class: "field" }, [h("span", { class: "name" }, [title]), value]), value };
}

/** @type {import("../panel.js").Mount} */
export function mountStatus(container, context) {
  const { store } = context;
  const fields = {
    link: field("link", "link"),
    role: field("role", "you"),
    driver: field("driver", "driver"),
    latency: field("latency", "latency"),
    rate: field("rate", "telemetry"),
    actuation: field("actuation", "actuators"),
    procedure: field("procedure", "procedure"),
    jitter: field("jitter", "jitter"),
  };
  container.classList.add("status");
  container.append(...Object.values(fields).map((f) => f.node));

  /**
   * @param {keyof typeof fields} name
   * @param {string} text
   * @param {string} [tone]
   */
  const show = (name, text, tone = "") => {
    const { value } = fields[name];
    if (value.textContent !== text) value.textContent = text;
    if ((value.dataset.tone ?? "") !== tone) value.dataset.tone = tone;
  };

  const render = () => {
    const s = store.state;
    const t = s.telemetry;
    const now = performance.now();
    if (s.link === "up") show("link", "up", "ok");
    else if (s.link === "connecting") show("link", "connecting…", "warn");
    else {
      const wait = s.retryAt === null ? 0 : Math.max(0, (s.retryAt - Date.now()) / 1000);
      show("link", `DOWN · retry in ${wait.toFixed(1)} s`, "bad");
    }
    show("role", s.role, s.role === "driver" ? "ok" : "");
    const someone = t !== null && (t.driver_held ?? t.driver);
    show(
      "driver",
      s.role === "driver" ? "you" : someone ? "someone else" : "nobody",
      s.role !== "driver" && someone ? "warn" : "",
    );
    const age = s.telemetryAt === null ? null : now - s.telemetryAt;
    const latency =
      s.role === "driver" && s.latencyMs !== null
        ? `${fmt(s.latencyMs, 0)} ms rtt`
        : age === null
          ? "—"
          : `age ${fmt(age, 0)} ms`;
    show("latency", latency, age !== null && age > 500 ? "bad" : "");
    const hz = s.hello?.telemetry_hz ?? 0;
    show("rate", `${s.telemetryRateHz} Hz`, hz > 0 && s.telemetryRateHz < hz * 0.8 ? "warn" : "");
    const act = t?.actuation ?? "—";
    show("actuation", t?.estop ? "E-STOP" : act.replaceAll("_", " "), t?.estop ? "bad" : act === "brake" ? "warn" : "");
    const proc = t?.procedure ?? "—";
    show("procedure", t?.step ? `${proc} · ${t.step}` : proc);
    show("jitter", t?.jitter_us === undefined ? "—" : `${fmt(t.jitter_us, 0)} µs (max ${fmt(t.max_jitter_us, 0)})`);
    setData(container, {
      link: s.link,
      role: s.role,
      someoneDrives: someone,
      latencyMs: s.latencyMs,
      ageMs: age,
      rateHz: s.telemetryRateHz,
    });
  };
  setInterval(render, 250);
  store.subscribe((_s, changed) => {
    if (changed.has("link") || changed.has("role")) render();
  });
}
