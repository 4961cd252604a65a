// The wire messages between the dashboard and the vehicle (docs/protocol.md), as JSDoc
// types for the type check, and the one place that turns a received text into a message.
// Units: metres, radians (φ > 0 turns left, θ counter-clockwise from the map's x axis),
// seconds, volts.

/**
 * @typedef {{ max_speed_m_s: number, max_steer_rad: number }} Limits
 * @typedef {{
 *   type: "hello", version: string, protocol?: number, role: Role, procedures: string[],
 *   limits: Limits, telemetry_hz: number, command_timeout_ms: number
 * }} Hello
 * @typedef {"viewer" | "driver"} Role
 * @typedef {{ x: number, y: number, theta: number }} Pose
 * @typedef {Pose & { cov?: number[] | null }} EkfPose
 * @typedef {{ truth: Pose | null, odometry: Pose | null, ekf: EkfPose | null }} Poses
 * @typedef {"brake" | "decelerate" | "drive_by_driver" | "drive_by_script"} Actuation
 * @typedef {{
 *   type: "telemetry", t_s: number, steer_rad: number, compass_rad: number | null,
 *   battery_v: number, speed_m_s: number, cmd_speed_m_s: number, cmd_steer_rad: number,
 *   estop: boolean, driver: boolean, driver_held?: boolean, procedure?: string,
 *   step?: string, actuation?: Actuation, applied_seq?: number | null,
 *   applied_t_ms?: number | null, cycle?: number, deadline_misses?: number,
 *   jitter_us?: number, max_jitter_us?: number, exceptions?: number[], pose: Poses,
 *   estimates?: Record<string, Pose | null>
 * }} Telemetry
 * @typedef {{ type: "control", role: Role }} Control
 * @typedef {{ type: "event", t_s?: number, kind: string, [key: string]: unknown }} RuntimeEvent
 * @typedef {{ type: "error", message: string }} ErrorMessage
 * @typedef {Hello | Telemetry | Control | RuntimeEvent | ErrorMessage} ServerMessage
 *
 * @typedef {{ type: "take_control", token: string }
 *   | { type: "release_control" }
 *   | { type: "drive", seq: number, speed: number, steer: number, t_ms: number }
 *   | { type: "estop" }
 *   | { type: "reset", token: string }
 *   | { type: "procedure", name: string }
 *   | { type: "stop" }} ClientMessage
 */

/** Limits used until the server's `hello` gives its own. */
export const DEFAULT_LIMITS = Object.freeze({ max_speed_m_s: 1, max_steer_rad: 0.4 });

const KNOWN = new Set(["hello", "telemetry", "control", "event", "error"]);

/**
 * Parses one received text; null for anything that is not a known message.
 * @param {string} text
 * @returns {ServerMessage | null}
 */
export function parseMessage(text) {
  /** @type {unknown} */
  let value;
  try {
    value = JSON.parse(text);
  } catch {
    return null;
  }
  if (typeof value !== "object" || value === null) return null;
  const type = /** @type {{ type?: unknown }} */ (value).type;
  if (typeof type !== "string" || !KNOWN.has(type)) return null;
  return /** @type {ServerMessage} */ (value);
}
