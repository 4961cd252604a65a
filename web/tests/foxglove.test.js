// The live Foxglove bridge against a real Foxglove WebSocket client (@foxglove/ws-protocol's
// FoxgloveClient over `ws`) and the real `odocab sim --foxglove`: the channels and their
// standard schemas are advertised, a subscriber gets telemetry, the frames and the
// vehicle's outline; a client-advertised geometry_msgs/Twist (json) at 20 Hz drives the
// vehicle through the dashboard's driver lock (refused while a dashboard client holds it),
// stopping the Twists brakes it, 1 Hz Twists get the too-slow warning, a malformed one an
// error, and unadvertising lets go of control. Not with ODOCAB_WEB_STUB (no bridge there).

import wsProtocol from "@foxglove/ws-protocol";
import assert from "node:assert/strict";
import { after, before, describe, test } from "node:test";
import WebSocket from "ws";
import { TOKEN, sleep, startServer, until } from "./harness.js";

// A CommonJS package: its named exports come through the default one.
const { FoxgloveClient } = wsProtocol;
const STUB = process.env.ODOCAB_WEB_STUB === "1";
const decoder = new TextDecoder();
/** Foxglove's Log levels (foxglove.Log.Level). */
const LEVEL = { INFO: 2, WARNING: 3, ERROR: 4 };

/**
 * The top-level fields of a protobuf message: number → value (a varint, or the bytes
 * of a length-delimited field; fixed-width fields are skipped), enough for Log and
 * FrameTransform.
 * @param {Uint8Array} bytes
 */
function protobufFields(bytes) {
  /** @type {Map<number, number | Uint8Array>} */
  const fields = new Map();
  let i = 0;
  const varint = () => {
    let value = 0;
    let shift = 0;
    for (;;) {
      const b = bytes[i++];
      value += (b & 0x7f) * 2 ** shift;
      shift += 7;
      if (b < 0x80) return value;
    }
  };
  while (i < bytes.length) {
    const key = varint();
    const [field, wire] = [Math.floor(key / 8), key % 8];
    if (wire === 0) fields.set(field, varint());
    else if (wire === 2) {
      const n = varint();
      fields.set(field, bytes.subarray(i, i + n));
      i += n;
    } else if (wire === 1) i += 8;
    else if (wire === 5) i += 4;
    else throw new Error(`wire type ${wire}`);
  }
  return fields;
}

/** @param {number | Uint8Array | undefined} v */
const text = (v) => (v instanceof Uint8Array ? decoder.decode(v) : "");

/** @type {import("./harness.js").Server} */
let server;
/** @type {FoxgloveClient} */
let client;
/** @type {any} */
let serverInfo;
/** @type {Map<string, any>} topic → advertised channel */
const channels = new Map();
/** @type {Map<number, string>} subscription id → topic */
const subscriptions = new Map();
/** @type {any[]} */
const dashboards = [];
/** @type {{ level: number, message: string, name: string, at: number }[]} */
const logs = [];
/** @type {Set<string>} child frames seen on /tf */
const frames = new Set();
let scenes = 0;

const latest = () => dashboards[dashboards.length - 1];
/** @param {number} since @param {number} level @param {RegExp} pattern */
const logged = (since, level, pattern) => logs.find((l) => l.at >= since && l.level === level && pattern.test(l.message));

/**
 * Publishes a Twist on `channel` every `periodMs` until the returned function is called.
 * @param {number} channel @param {number} periodMs @param {{ x: number, z: number }} twist
 */
function publishEvery(channel, periodMs, twist) {
  const send = () =>
    client.sendMessage(
      channel,
      new TextEncoder().encode(
        JSON.stringify({ linear: { x: twist.x, y: 0, z: 0 }, angular: { x: 0, y: 0, z: twist.z } }),
      ),
    );
  send();
  const timer = setInterval(send, periodMs);
  return () => clearInterval(timer);
}

describe("the live Foxglove bridge", { skip: STUB ? "the stub server has no Foxglove bridge" : false }, () => {
  before(async () => {
    server = await startServer({ args: ["--foxglove", "127.0.0.1:0"] });
    assert.match(server.foxglove ?? "", /^ws:\/\/127\.0\.0\.1:\d+$/, "the bridge's address is printed");
    // The SDK's server names the same protocol foxglove.sdk.v1 (the Foxglove app offers
    // both names); the package's client knows it as foxglove.websocket.v1.
    const ws = new WebSocket(server.foxglove, ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    client = new FoxgloveClient({ ws: /** @type {any} */ (ws) });
    client.on("error", (e) => {
      throw e;
    });
    client.on("serverInfo", (info) => {
      serverInfo = info;
    });
    client.on("advertise", (list) => {
      for (const c of list) channels.set(c.topic, c);
    });
    client.on("message", ({ subscriptionId, data }) => {
      const topic = subscriptions.get(subscriptionId);
      const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
      if (topic === "/odocab/dashboard") dashboards.push(JSON.parse(decoder.decode(bytes)));
      else if (topic === "/odocab/log") {
        const f = protobufFields(bytes);
        logs.push({ level: Number(f.get(2) ?? 0), message: text(f.get(3)), name: text(f.get(4)), at: Date.now() });
      } else if (topic === "/tf") frames.add(text(protobufFields(bytes).get(3)));
      else if (topic === "/odocab/vehicle") scenes += 1;
    });
  });

  after(async () => {
    client?.close();
    await server?.stop();
  });

  test("advertises its channels on standard schemas", async () => {
    await until(() => serverInfo, { what: "serverInfo" });
    assert.ok(serverInfo.capabilities.includes("clientPublish"));
    assert.ok(serverInfo.supportedEncodings.includes("json"));
    await until(() => channels.has("/odocab/pose/ekf"), { timeout: 10_000, what: "the estimators' pose channels" });
    const expect = {
      "/tf": "foxglove.FrameTransform",
      "/odocab/vehicle": "foxglove.SceneUpdate",
      "/odocab/log": "foxglove.Log",
      "/odocab/pose/ekf": "foxglove.PoseInFrame",
      "/odocab/pose/odometry": "foxglove.PoseInFrame",
      "/odocab/pose/truth": "foxglove.PoseInFrame",
    };
    for (const [topic, schemaName] of Object.entries(expect)) {
      const c = channels.get(topic);
      assert.ok(c, `${topic} advertised`);
      assert.equal(c.schemaName, schemaName, topic);
      assert.equal(c.encoding, "protobuf", topic);
    }
    const d = channels.get("/odocab/dashboard");
    assert.equal(d.encoding, "json");
    assert.equal(d.schemaEncoding, "jsonschema");
    assert.equal(JSON.parse(d.schema).properties.speed_m_s.type, "number");
  });

  test("a subscriber gets telemetry, the frames and the vehicle's outline", async () => {
    for (const topic of ["/odocab/dashboard", "/odocab/log", "/tf", "/odocab/vehicle"]) {
      subscriptions.set(client.subscribe(channels.get(topic).id), topic);
    }
    await until(() => dashboards.length >= 10, { what: "dashboard messages" });
    const d = latest();
    assert.equal(typeof d.t_s, "number");
    assert.ok(d.battery_v > 0, "battery voltage");
    assert.equal(d.speed_m_s, 0);
    assert.equal(d.teleop, false);
    await until(() => scenes > 0, { timeout: 1000, what: "the outline, sent on subscribe" });
    await until(() => ["base_link", "ekf", "odometry"].every((f) => frames.has(f)), { what: "the frames" });
  });

  test("while a dashboard client drives, Foxglove's Twists are refused", async () => {
    const dash = new WebSocket(new URL("ws", server.url.replace(/^http/, "ws")).href);
    /** @type {any[]} */
    const replies = [];
    dash.on("message", (m) => replies.push(JSON.parse(String(m))));
    await new Promise((r) => dash.once("open", r));
    dash.send(JSON.stringify({ type: "take_control", token: TOKEN }));
    await until(() => replies.find((r) => r.type === "control" && r.role === "driver"), { what: "dashboard control" });
    const since = Date.now();
    const twist = client.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/Twist" });
    const stop = publishEvery(twist, 50, { x: 1, z: 0 });
    try {
      await until(() => logged(since, LEVEL.WARNING, /refused: a dashboard client holds control/), {
        what: "the refusal in the log",
      });
      await sleep(500);
      assert.equal(latest().cmd_speed_m_s, 0, "not driven");
      assert.equal(latest().teleop, false);
    } finally {
      stop();
      client.unadvertise(twist);
      dash.close();
    }
    await until(() => latest().driver_held === false, { what: "the dashboard's release" });
  });

  test("Twists at 20 Hz drive the vehicle; when they stop it brakes", async (t) => {
    const since = Date.now();
    const twist = client.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/Twist" });
    const stop = publishEvery(twist, 50, { x: 1, z: 0.2 });
    let stopped = 0;
    try {
      await until(() => latest().speed_m_s > 0.3, { timeout: 5000, what: "the vehicle moving" });
      const d = latest();
      assert.equal(d.teleop, true);
      assert.equal(d.driver_held, true);
      assert.equal(d.cmd_speed_m_s, 1);
      assert.ok(d.cmd_steer_rad > 0, "a left turn for a positive yaw rate");
      assert.ok(logged(since, LEVEL.INFO, /Foxglove took control/), "control taken, in the log");
    } finally {
      stop();
      stopped = Date.now();
    }
    // The command timeout (250 ms) brakes it: the command in force drops to 0 at once,
    // the speed within the stop.
    await until(() => latest().cmd_speed_m_s === 0, { timeout: 600, what: "the brake after the timeout" });
    const braked = Date.now() - stopped;
    await until(() => Math.abs(latest().speed_m_s) < 0.01, { timeout: 3000, what: "the vehicle at rest" });
    t.diagnostic(`command 0 after ${braked} ms, at rest after ${Date.now() - stopped} ms`);
    assert.ok(!logged(since, LEVEL.WARNING, /Publish rate/), "no slow-rate warning at 20 Hz");
    client.unadvertise(twist);
  });

  test("Twists at 1 Hz get the too-slow warning", async () => {
    const since = Date.now();
    const dash = new WebSocket(new URL("ws", server.url.replace(/^http/, "ws")).href);
    /** @type {any[]} */
    const events = [];
    dash.on("message", (m) => {
      const msg = JSON.parse(String(m));
      if (msg.type === "event") events.push(msg);
    });
    await new Promise((r) => dash.once("open", r));
    const twist = client.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/Twist" });
    const stop = publishEvery(twist, 1000, { x: 0.5, z: 0 });
    try {
      const w = await until(() => logged(since, LEVEL.WARNING, /Publish rate/), {
        timeout: 5000,
        what: "the slow-rate warning",
      });
      assert.match(w.message, /1\.0 Hz/);
      assert.match(w.message, /10 Hz or more/);
      assert.equal(w.name, "foxglove-bridge");
      // The dashboard's viewers get it as an event.
      const e = await until(() => events.find((m) => m.kind === "commands_too_slow"), {
        what: "the commands_too_slow event",
      });
      assert.equal(e.source, "foxglove");
      assert.ok(Math.abs(e.rate_hz - 1) < 0.2, `rate ${e.rate_hz}`);
      assert.equal(e.timeout_ms, 250);
    } finally {
      stop();
      dash.close();
    }
    // A malformed Twist: an error in the log, and the bridge goes on.
    const bad = Date.now();
    client.sendMessage(twist, new TextEncoder().encode('{"linear":{"x":"fast"}}'));
    await until(() => logged(bad, LEVEL.ERROR, /refused: not a geometry_msgs\/Twist/), { what: "the error" });
    const n = dashboards.length;
    await until(() => dashboards.length > n + 5, { what: "telemetry after the malformed Twist" });
    // Unadvertising lets go of control.
    client.unadvertise(twist);
    await until(() => latest().teleop === false && latest().driver_held === false, { what: "control released" });
    assert.ok(logged(bad, LEVEL.INFO, /control released/));
  });
});
