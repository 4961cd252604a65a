// The one telemetry store. The link writes into it; panels subscribe to it and never to
// each other. State is replaced key by key (`update`), and subscribers learn which keys
// changed; log entries (runtime events, errors, link changes) go to their own listeners.

/**
 * @typedef {import("./protocol.js").Hello} Hello
 * @typedef {import("./protocol.js").Telemetry} Telemetry
 * @typedef {import("./protocol.js").Role} Role
 * @typedef {"connecting" | "up" | "down"} LinkState
 * @typedef {{
 *   link: LinkState,
 *   retryAt: number | null,
 *   hello: Hello | null,
 *   role: Role,
 *   telemetry: Telemetry | null,
 *   telemetryAt: number | null,
 *   telemetryRateHz: number,
 *   latencyMs: number | null,
 *   driving: boolean,
 *   launching: string | null,
 *   stick: { x: number, y: number, source: string | null },
 * }} State
 * @typedef {keyof State} Key
 * @typedef {{ at: number, t_s: number | null, level: "info" | "warn" | "error", kind: string, text: string }} LogEntry
 * @typedef {(state: State, changed: ReadonlySet<Key>) => void} Listener
 */

/** @returns {State} */
function initialState() {
  return {
    link: "connecting",
    retryAt: null,
    hello: null,
    role: "viewer",
    telemetry: null,
    telemetryAt: null,
    telemetryRateHz: 0,
    latencyMs: null,
    driving: false,
    launching: null,
    stick: { x: 0, y: 0, source: null },
  };
}

export class Store {
  constructor() {
    /** @type {State} */
    this.state = initialState();
    /** @type {Set<Listener>} */
    this.listeners = new Set();
    /** @type {Set<(entry: LogEntry) => void>} */
    this.logListeners = new Set();
    /** @type {LogEntry[]} the latest entries, oldest first */
    this.entries = [];
    /** @type {Set<Key>[]} changes not yet told, when an update comes from a listener */
    this.pending = [];
    this.notifying = false;
  }

  /**
   * Calls `fn` now with every key, then after each update with the keys it changed.
   * @param {Listener} fn
   * @returns {() => void} unsubscribes
   */
  subscribe(fn) {
    this.listeners.add(fn);
    fn(this.state, new Set(/** @type {Key[]} */ (Object.keys(this.state))));
    return () => this.listeners.delete(fn);
  }

  /** @param {Partial<State>} patch */
  update(patch) {
    /** @type {Set<Key>} */
    const changed = new Set();
    for (const key of /** @type {Key[]} */ (Object.keys(patch))) {
      if (this.state[key] !== patch[key]) changed.add(key);
    }
    if (changed.size === 0) return;
    this.state = { ...this.state, ...patch };
    // A listener's own update is told after the current round, so every listener sees
    // the changes in the order they were made.
    this.pending.push(changed);
    if (this.notifying) return;
    this.notifying = true;
    try {
      for (let next = this.pending.shift(); next; next = this.pending.shift()) {
        for (const fn of this.listeners) {
          try {
            fn(this.state, next);
          } catch (err) {
            console.error("store listener failed", err);
          }
        }
      }
    } finally {
      this.notifying = false;
      this.pending = [];
    }
  }

  /**
   * Replays the kept entries to `fn`, then calls it with each new one.
   * @param {(entry: LogEntry) => void} fn
   * @returns {() => void} unsubscribes
   */
  onLog(fn) {
    for (const entry of this.entries) fn(entry);
    this.logListeners.add(fn);
    return () => this.logListeners.delete(fn);
  }

  /** @param {Omit<LogEntry, "at">} entry */
  log(entry) {
    const full = { ...entry, at: Date.now() };
    this.entries.push(full);
    if (this.entries.length > 500) this.entries.splice(0, this.entries.length - 500);
    for (const fn of this.logListeners) fn(full);
  }
}
