// Everything the page sends. Inputs (pad, keyboard, gamepad) set a stick position in
// [-1, 1]² (x right, y up); the commander turns it into `drive` messages at 20 Hz while
// this page is the driver and the link is up, even with the stick held still, with a
// growing `seq`. Up is forward speed, left is positive φ (a left turn), both scaled to
// the `limits` of `hello`. No input engaged means speed 0 and φ 0 (stop on release).
//
// Never a stale command: when the link drops, the role changes, the e-stop latches or
// the page is hidden, every input is forgotten and must be engaged anew; with the link
// down nothing is sent at all, and after a reconnect the page is a viewer until the user
// takes control again.
//
// Launching a procedure: the runtime changes procedure only with the vehicle braked at
// rest, and a driver's stream of `drive` keeps manual driving's actuators live even at
// speed 0. So the launch (allowed only at rest, stick released) pauses the stream until
// the runtime's watchdog has braked (`actuation` "brake"), sends `procedure`, and resumes
// the stream once the runtime reports the start (or refuses, or LAUNCH_TIMEOUT_MS pass).

import { DEFAULT_LIMITS } from "./protocol.js";

/**
 * @typedef {import("./store.js").Store} Store
 * @typedef {import("./store.js").State} State
 * @typedef {import("./link.js").Link} Link
 * @typedef {import("./protocol.js").Limits} Limits
 * @typedef {"pad" | "keys" | "gamepad"} Source
 */

export const DRIVE_PERIOD_MS = 50;
/** How long a launch may pause the drive stream before it gives up. */
const LAUNCH_TIMEOUT_MS = 3000;
/** |speed| below which the vehicle counts as at rest for a launch, m/s. */
const AT_REST_M_S = 0.05;

/** @param {number} v */
const clamp1 = (v) => Math.max(-1, Math.min(1, Number.isFinite(v) ? v : 0));

export class Commander {
  /**
   * @param {Store} store
   * @param {Link} link
   */
  constructor(store, link) {
    this.store = store;
    this.link = link;
    this.seq = 0;
    /** @type {Map<Source, { x: number, y: number, since: number }>} engaged inputs */
    this.inputs = new Map();
    /** @type {Map<number, { at: number, tMs: number }>} seq → when sent (performance.now(), t_ms) */
    this.sentAt = new Map();
    this.lastApplied = -1;
    /** @type {ReturnType<typeof setInterval> | null} */
    this.timer = null;
    this.wasEstop = false;
    /** @type {{ name: string, deadline: number, sent: boolean } | null} a launch under way */
    this.launching = null;
    store.subscribe((state, changed) => this.onState(state, changed));
    link.onMessage((m) => {
      if (this.launching === null || !this.launching.sent || m.type !== "event") return;
      if (m.kind === "procedure_started" && m.name === this.launching.name) this.endLaunch(null);
      else if (m.kind === "refused") this.endLaunch(`${this.launching.name} refused`);
    });
    document.addEventListener("visibilitychange", () => {
      if (document.hidden) this.forgetInputs();
    });
    window.addEventListener("blur", () => this.forgetInputs());
  }

  /** @returns {Limits} */
  get limits() {
    return this.store.state.hello?.limits ?? DEFAULT_LIMITS;
  }

  /** Whether inputs drive the vehicle: this page is the driver on a live link. */
  get canDrive() {
    return this.store.state.role === "driver" && this.store.state.link === "up";
  }

  /**
   * An input is engaged at (x, y); the latest engaged input wins.
   * @param {Source} source
   * @param {number} x right, in [-1, 1]
   * @param {number} y up (forward), in [-1, 1]
   */
  setInput(source, x, y) {
    if (this.launching !== null) this.endLaunch(`${this.launching.name}: launch cancelled by the stick`);
    const held = this.inputs.get(source);
    this.inputs.set(source, { x: clamp1(x), y: clamp1(y), since: held?.since ?? performance.now() });
    this.publishStick();
  }

  /** @param {Source} source */
  releaseInput(source) {
    if (this.inputs.delete(source)) this.publishStick();
  }

  forgetInputs() {
    if (this.inputs.size === 0) return;
    this.inputs.clear();
    this.publishStick();
  }

  /** The input in force: the one engaged last. */
  current() {
    /** @type {{ x: number, y: number, source: string | null }} */
    let best = { x: 0, y: 0, source: null };
    let since = -Infinity;
    for (const [source, input] of this.inputs) {
      if (input.since > since) {
        since = input.since;
        best = { x: input.x, y: input.y, source };
      }
    }
    return best;
  }

  publishStick() {
    this.store.update({ stick: this.current() });
  }

  /** The drive command the stick asks for now, in the vehicle's units. */
  command() {
    const { x, y } = this.current();
    const { max_speed_m_s, max_steer_rad } = this.limits;
    return { speed: y * max_speed_m_s, steer: -x * max_steer_rad };
  }

  /**
   * @param {State} state
   * @param {ReadonlySet<import("./store.js").Key>} changed
   */
  onState(state, changed) {
    if (changed.has("link") || changed.has("role")) {
      this.forgetInputs();
      if (this.launching !== null) this.endLaunch(null);
      const drive = state.role === "driver" && state.link === "up";
      if (drive && this.timer === null) {
        this.timer = setInterval(() => this.tick(), DRIVE_PERIOD_MS);
        this.tick();
      } else if (!drive && this.timer !== null) {
        clearInterval(this.timer);
        this.timer = null;
      }
      if (state.driving !== drive) this.store.update({ driving: drive });
    }
    if (changed.has("telemetry") && state.telemetry !== null) {
      const t = state.telemetry;
      if (t.estop && !this.wasEstop) this.forgetInputs();
      this.wasEstop = t.estop;
      this.measureLatency(t.applied_seq ?? null, t.applied_t_ms ?? null);
    }
  }

  /** One 20 Hz period: the stick's command, or nothing when the link is not up. */
  tick() {
    if (!this.canDrive) return;
    if (this.launching !== null) {
      this.stepLaunch();
      return;
    }
    const { speed, steer } = this.command();
    this.seq += 1;
    const tMs = Date.now();
    const sent = this.link.send({ type: "drive", seq: this.seq, speed, steer, t_ms: tMs });
    if (!sent) return;
    this.sentAt.set(this.seq, { at: performance.now(), tMs });
    if (this.sentAt.size > 200) {
      const oldest = this.sentAt.keys().next().value;
      if (oldest !== undefined) this.sentAt.delete(oldest);
    }
  }

  /**
   * The round trip of the command the telemetry reports applied, if it is one of ours
   * (its `t_ms` echoed, where the server echoes it, tells ours from a former driver's).
   * @param {number | null} applied the telemetry's `applied_seq`
   * @param {number | null} appliedTMs the telemetry's `applied_t_ms`
   */
  measureLatency(applied, appliedTMs) {
    if (applied === null || applied === this.lastApplied) return;
    this.lastApplied = applied;
    const sent = this.sentAt.get(applied);
    if (sent !== undefined && (appliedTMs === null || appliedTMs === sent.tMs)) {
      this.store.update({ latencyMs: performance.now() - sent.at });
    }
  }

  estop() {
    // Taken from every client, driver or not; the button works even before `hello`.
    this.forgetInputs();
    if (!this.link.send({ type: "estop" })) {
      this.store.log({ t_s: null, level: "error", kind: "estop", text: "e-stop not sent: link down" });
    }
  }

  /** @param {string} token */
  takeControl(token) {
    this.link.send({ type: "take_control", token });
  }

  releaseControl() {
    this.forgetInputs();
    this.link.send({ type: "release_control" });
  }

  /** @param {string} token */
  reset(token) {
    this.link.send({ type: "reset", token });
  }

  /**
   * Starts procedure `name` (see the launch above); only the driver, at rest.
   * @param {string} name
   */
  procedure(name) {
    const t = this.store.state.telemetry;
    if (!this.canDrive || this.launching !== null) return;
    if (this.inputs.size > 0 || t === null || Math.abs(t.speed_m_s) > AT_REST_M_S) {
      this.store.log({ t_s: null, level: "warn", kind: "launch", text: `${name}: stop the vehicle and let go of the stick first` });
      return;
    }
    this.launching = { name, deadline: performance.now() + LAUNCH_TIMEOUT_MS, sent: false };
    this.store.update({ launching: name });
  }

  /** One period of a launch: no `drive`; `procedure` once the runtime has braked. */
  stepLaunch() {
    const launch = this.launching;
    if (launch === null) return;
    if (performance.now() > launch.deadline) {
      this.endLaunch(`${launch.name}: the runtime did not start it`);
      return;
    }
    const t = this.store.state.telemetry;
    if (!launch.sent && t !== null && t.actuation === "brake" && Math.abs(t.speed_m_s) <= AT_REST_M_S) {
      launch.sent = this.link.send({ type: "procedure", name: launch.name });
    }
  }

  /** @param {string | null} failure why the launch ended without a start, if it did */
  endLaunch(failure) {
    if (failure !== null) this.store.log({ t_s: null, level: "warn", kind: "launch", text: failure });
    this.launching = null;
    this.store.update({ launching: null });
  }

  /** A controlled stop of the running procedure. */
  stopProcedure() {
    this.link.send({ type: "stop" });
  }
}
