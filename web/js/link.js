// The one connection to the vehicle: a WebSocket that feeds the store, reconnects by
// itself with a growing back-off, and counts as up only from the server's `hello` until
// the socket closes or falls silent (a half-open connection sends nothing: after
// `silenceMs` without a message the link is declared down and redialled).

import { parseMessage } from "./protocol.js";

/**
 * @typedef {import("./store.js").Store} Store
 * @typedef {import("./protocol.js").ClientMessage} ClientMessage
 * @typedef {import("./protocol.js").ServerMessage} ServerMessage
 * @typedef {import("./protocol.js").RuntimeEvent} RuntimeEvent
 */

const BACKOFF_MS = [250, 500, 1000, 2000, 4000];
const MAX_BACKOFF_MS = 5000;

/**
 * One line for a runtime event, from the fields its kind carries.
 * @param {RuntimeEvent} event
 * @returns {{ level: "info" | "warn" | "error", text: string }}
 */
export function describeEvent(event) {
  const { type: _type, t_s: _t, kind, ...rest } = event;
  /** @param {string} key */
  const field = (key) => (rest[key] === undefined || rest[key] === null ? "" : String(rest[key]));
  /** @param {string} key */
  const num = (key) => (typeof rest[key] === "number" ? /** @type {number} */ (rest[key]).toFixed(2) : "?");
  switch (kind) {
    case "exception": {
      const level = Number(rest.level);
      return {
        level: level >= 2 ? "error" : "warn",
        text: `exception ${field("event")} (type ${field("level")})`,
      };
    }
    case "procedure_started":
      return { level: "info", text: `procedure ${field("name")} started` };
    case "step": {
      const cause = field("cause");
      return { level: "info", text: `${field("name")}: ${field("step")}${cause ? ` (on ${cause})` : ""}` };
    }
    case "procedure_ended":
      return {
        level: field("outcome") === "done" ? "info" : "warn",
        text: `procedure ${field("name")} ended: ${field("outcome")}`,
      };
    case "refused":
      return { level: "warn", text: `refused: ${field("reason")}` };
    case "estop_requested":
      return { level: "error", text: `E-STOP pressed by a ${field("by")}` };
    case "estop_reset":
      return { level: "info", text: "e-stop reset" };
    case "control_taken":
      return { level: "info", text: "a driver took control" };
    case "control_released":
      return { level: "info", text: `the driver let go (${field("reason")})` };
    case "command_clamped":
      return {
        level: "warn",
        text: `command ${field("seq")} clamped: ${num("speed")} m/s, ${num("steer")} rad → ${num(
          "applied_speed",
        )} m/s, ${num("applied_steer")} rad`,
      };
    case "commands_too_slow":
      return {
        level: "warn",
        text: `${field("source")} teleop at ${num("rate_hz")} Hz, slower than the ${field(
          "timeout_ms",
        )} ms command timeout: the vehicle brakes between commands (raise the Teleop panel's publish rate)`,
      };
    default:
      return {
        level: "info",
        text: Object.keys(rest).length ? `${kind} ${JSON.stringify(rest)}` : kind,
      };
  }
}

export class Link {
  /**
   * @param {Store} store
   * @param {string} url the WebSocket's address
   * @param {{ silenceMs?: number }} [options] `silenceMs`: the least silence that drops
   *   the link (default 2 s; at least three telemetry periods)
   */
  constructor(store, url, options = {}) {
    this.store = store;
    this.url = url;
    this.minSilenceMs = options.silenceMs ?? 2000;
    this.silenceMs = this.minSilenceMs;
    /** @type {WebSocket | null} */
    this.socket = null;
    this.attempt = 0;
    this.lastMessageAt = 0;
    /** @type {number[]} arrival times of the last second's telemetry */
    this.arrivals = [];
    /** @type {ReturnType<typeof setTimeout> | null} */
    this.retryTimer = null;
    /** @type {Set<(message: ServerMessage) => void>} */
    this.messageListeners = new Set();
    this.watchdog = setInterval(() => this.checkSilence(), 250);
  }

  /** Whether a `hello` arrived on the open socket: commands can be sent. */
  get up() {
    return this.store.state.link === "up" && this.socket?.readyState === WebSocket.OPEN;
  }

  /** @param {(message: ServerMessage) => void} fn */
  onMessage(fn) {
    this.messageListeners.add(fn);
    return () => this.messageListeners.delete(fn);
  }

  start() {
    if (this.retryTimer !== null) clearTimeout(this.retryTimer);
    this.retryTimer = null;
    this.store.update({ link: "connecting", retryAt: null });
    let socket;
    try {
      socket = new WebSocket(this.url);
    } catch (err) {
      this.store.log({ t_s: null, level: "error", kind: "link", text: `cannot open ${this.url}: ${err}` });
      this.down();
      return;
    }
    this.socket = socket;
    socket.onmessage = (ev) => {
      if (typeof ev.data === "string") this.receive(ev.data);
    };
    socket.onclose = () => {
      if (this.socket === socket) this.down();
    };
    // An error is always followed by a close; nothing to do here but not to throw.
    socket.onerror = () => {};
  }

  /** Dials again now, cancelling the pending back-off. */
  retryNow() {
    if (this.store.state.link === "down") {
      this.attempt = 0;
      this.start();
    }
  }

  /**
   * Sends one message; false (and nothing sent) when the link is not up.
   * @param {ClientMessage} message
   */
  send(message) {
    if (!this.up || this.socket === null) return false;
    this.socket.send(JSON.stringify(message));
    return true;
  }

  /** @param {string} text */
  receive(text) {
    const message = parseMessage(text);
    if (message === null) return;
    const now = performance.now();
    this.lastMessageAt = now;
    switch (message.type) {
      case "hello":
        this.attempt = 0;
        this.silenceMs = Math.max(this.minSilenceMs, message.telemetry_hz > 0 ? 3000 / message.telemetry_hz : 0);
        this.store.update({ link: "up", retryAt: null, hello: message, role: message.role });
        this.store.log({ t_s: null, level: "info", kind: "link", text: `connected as ${message.role}` });
        break;
      case "telemetry": {
        this.arrivals.push(now);
        while (this.arrivals.length > 0 && this.arrivals[0] < now - 1000) this.arrivals.shift();
        this.store.update({
          telemetry: message,
          telemetryAt: now,
          telemetryRateHz: this.arrivals.length,
        });
        break;
      }
      case "control":
        this.store.update({ role: message.role });
        this.store.log({ t_s: null, level: "info", kind: "control", text: `you are ${message.role}` });
        break;
      case "event": {
        const { level, text } = describeEvent(message);
        this.store.log({ t_s: message.t_s ?? null, level, kind: message.kind, text });
        break;
      }
      case "error":
        this.store.log({ t_s: null, level: "error", kind: "error", text: message.message });
        break;
    }
    for (const fn of this.messageListeners) fn(message);
  }

  checkSilence() {
    const state = this.store.state;
    const now = performance.now();
    if (state.link === "up" && now - this.lastMessageAt > this.silenceMs) {
      this.store.log({
        t_s: null,
        level: "error",
        kind: "link",
        text: `nothing received for ${(this.silenceMs / 1000).toFixed(1)} s`,
      });
      this.down();
    }
    if (state.telemetryRateHz > 0 && state.telemetryAt !== null && now - state.telemetryAt > 1000) {
      this.arrivals = [];
      this.store.update({ telemetryRateHz: 0 });
    }
  }

  /** The link is lost: forget the socket, drop the role, and dial again after a back-off. */
  down() {
    const socket = this.socket;
    this.socket = null;
    if (socket !== null) {
      socket.onclose = null;
      socket.onmessage = null;
      if (socket.readyState === WebSocket.OPEN || socket.readyState === WebSocket.CONNECTING) {
        socket.close();
      }
    }
    const wasUp = this.store.state.link === "up";
    const base = BACKOFF_MS[Math.min(this.attempt, BACKOFF_MS.length - 1)] ?? MAX_BACKOFF_MS;
    const delay = Math.min(MAX_BACKOFF_MS, base * (0.8 + 0.4 * Math.random()));
    this.attempt += 1;
    this.arrivals = [];
    this.store.update({
      link: "down",
      role: "viewer",
      retryAt: Date.now() + delay,
      telemetryRateHz: 0,
    });
    if (wasUp) this.store.log({ t_s: null, level: "error", kind: "link", text: "link down" });
    if (this.retryTimer !== null) clearTimeout(this.retryTimer);
    this.retryTimer = setTimeout(() => this.start(), delay);
  }
}
