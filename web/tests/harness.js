// What the browser tests share: the server under test (the real `odocab sim`, built by
// `cargo build -p odocab`; ODOCAB_WEB_STUB=1 runs tests/stub-server.js instead, for work
// on the page alone), Debian's Chromium through playwright-core, pages that record their
// console errors and WebSocket frames, polling, and screenshots.

import { spawn } from "node:child_process";
import { existsSync, mkdirSync } from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const HERE = path.dirname(fileURLToPath(import.meta.url));
export const ROOT = path.resolve(HERE, "..", "..");
export const SCREENSHOTS = path.join(HERE, "screenshots");
export const TOKEN = "test-token";
const BINARY = process.env.ODOCAB_BIN ?? path.join(ROOT, "target", "debug", "odocab");
const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";

/**
 * Starts the server and waits for its two lines (`dashboard: URL`, `driver token: T`).
 * @param {{ bind?: string, args?: string[] }} [options] `--bind` (default 127.0.0.1:0, any
 *   free port); more arguments of `odocab sim` (not for the stub)
 */
export async function startServer(options = {}) {
  const bind = options.bind ?? "127.0.0.1:0";
  const stub = process.env.ODOCAB_WEB_STUB === "1";
  const [cmd, args] = stub
    ? [process.execPath, [path.join(HERE, "stub-server.js"), "--bind", bind, "--token", TOKEN]]
    : [BINARY, ["sim", "--bind", bind, "--token", TOKEN, "--calibration", "nominal", ...(options.args ?? [])]];
  if (!stub && !existsSync(BINARY)) throw new Error(`${BINARY} is missing: run cargo build -p odocab`);
  const child = spawn(cmd, args, { stdio: ["ignore", "pipe", "pipe"] });
  let stderr = "";
  child.stderr.on("data", (d) => {
    stderr += d;
  });
  const lines = await new Promise((resolve, reject) => {
    let out = "";
    /** @type {Record<string, string>} */
    const found = {};
    const timer = setTimeout(() => reject(new Error(`server printed no address in 60 s:\n${out}\n${stderr}`)), 60_000);
    child.stdout.on("data", (d) => {
      out += d;
      const url = /^dashboard: (http:\/\/\S+)$/m.exec(out);
      const token = /^driver token: (\S+)$/m.exec(out);
      if (url && token) {
        found.url = url[1];
        found.token = token[1];
        // `--foxglove ADDR` prints its line first.
        const foxglove = /^foxglove: (ws:\/\/\S+)$/m.exec(out);
        if (foxglove) found.foxglove = foxglove[1];
        clearTimeout(timer);
        resolve(found);
      }
    });
    child.on("exit", (code) => {
      clearTimeout(timer);
      reject(new Error(`server exited (${code}) before it printed its address:\n${out}\n${stderr}`));
    });
  });
  const url = new URL(lines.url);
  return {
    url: url.href,
    port: Number(url.port),
    token: lines.token,
    /** The Foxglove bridge's `ws://` address (with `--foxglove`). */
    foxglove: lines.foxglove,
    child,
    stderr: () => stderr,
    /** Stops the server (SIGINT, as Ctrl-C; SIGKILL if it lingers). */
    async stop() {
      if (child.exitCode !== null || child.signalCode !== null) return;
      const exited = new Promise((r) => child.once("exit", r));
      child.kill("SIGINT");
      const timer = setTimeout(() => child.kill("SIGKILL"), 5000);
      await exited;
      clearTimeout(timer);
    },
  };
}

/** @typedef {Awaited<ReturnType<typeof startServer>>} Server */

export function launchBrowser() {
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    // As root (CI, containers) Chromium's sandbox cannot start.
    args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
  });
}

/**
 * A page in its own browser context (its own storage, like another station), recording
 * console errors, page errors and the frames it sends on its WebSocket.
 * @param {import("playwright-core").Browser} browser
 * @param {string} url
 */
export async function openPage(browser, url) {
  const context = await browser.newContext({ viewport: { width: 1440, height: 900 }, deviceScaleFactor: 1 });
  const page = await context.newPage();
  /** @type {string[]} */
  const errors = [];
  /** @type {{ at: number, message: any }[]} */
  const sent = [];
  page.on("console", (m) => {
    if (m.type() === "error") errors.push(`console: ${m.text()}`);
  });
  page.on("pageerror", (e) => errors.push(`page: ${e.message}`));
  page.on("websocket", (ws) => {
    ws.on("framesent", (f) => {
      try {
        sent.push({ at: Date.now(), message: JSON.parse(String(f.payload)) });
      } catch {
        sent.push({ at: Date.now(), message: { unparsed: String(f.payload) } });
      }
    });
  });
  await page.goto(url);
  await page.locator('#status[data-link="up"]').waitFor({ timeout: 10_000 });
  return {
    page,
    context,
    errors,
    sent,
    /** The drive messages sent since `since` (ms, Date.now()). */
    drives(since = 0) {
      return sent.filter((s) => s.at >= since && s.message.type === "drive").map((s) => s.message);
    },
  };
}

/** @typedef {Awaited<ReturnType<typeof openPage>>} Station */

/**
 * Polls `fn` until it returns a truthy value; that value, or an error after `timeout` ms.
 * @template T
 * @param {() => Promise<T> | T} fn
 * @param {{ timeout?: number, interval?: number, what?: string }} [options]
 * @returns {Promise<T>}
 */
export async function until(fn, options = {}) {
  const { timeout = 5000, interval = 50, what = "condition" } = options;
  const end = Date.now() + timeout;
  let last;
  for (;;) {
    try {
      last = await fn();
      if (last) return last;
    } catch (err) {
      last = err;
    }
    if (Date.now() > end) throw new Error(`timed out after ${timeout} ms waiting for ${what} (last: ${String(last)})`);
    await sleep(interval);
  }
}

/** @param {number} ms */
export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/**
 * The server's latest telemetry.
 * @param {string} base the dashboard's URL
 */
export async function telemetry(base) {
  const res = await fetch(new URL("api/telemetry", base));
  if (!res.ok) throw new Error(`GET /api/telemetry: ${res.status}`);
  return res.json();
}

/**
 * Saves a screenshot of each page under tests/screenshots/NAME-i.png.
 * @param {string} name
 * @param {(import("playwright-core").Page | undefined)[]} pages
 */
export async function screenshot(name, pages) {
  mkdirSync(SCREENSHOTS, { recursive: true });
  let i = 0;
  for (const page of pages) {
    if (!page || page.isClosed()) continue;
    const suffix = pages.length > 1 ? `-${i++}` : "";
    await page.screenshot({ path: path.join(SCREENSHOTS, `${name}${suffix}.png`) }).catch(() => {});
  }
}

/**
 * The data-* attributes of a panel, numbers parsed (empty → null).
 * @param {import("playwright-core").Page} page
 * @param {string} id the panel's element id
 */
export async function panelData(page, id) {
  const data = await page.locator(`#${id}`).evaluate((el) => ({ ...el.dataset }));
  /** @type {Record<string, any>} */
  const out = {};
  for (const [k, v] of Object.entries(data)) {
    if (v === "") out[k] = null;
    else if (v === "true" || v === "false") out[k] = v === "true";
    else if (Number.isFinite(Number(v))) out[k] = Number(v);
    else out[k] = v;
  }
  return out;
}
