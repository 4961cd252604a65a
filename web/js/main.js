// The dashboard's entry point: one store, one link, one commander, and the panels.
// index.html lists the containers (`data-panel="name"`); PANELS maps each name to its
// module. A new panel is a new module and one line here, and touches nothing else.

import { Commander } from "./commander.js";
import { Link } from "./link.js";
import { Store } from "./store.js";
import { mountBanner } from "./panels/banner.js";
import { mountBattery } from "./panels/battery.js";
import { mountChart } from "./panels/chart.js";
import { mountCompass } from "./panels/compass.js";
import { mountControl } from "./panels/control.js";
import { mountEstop } from "./panels/estop.js";
import { mountLog } from "./panels/log.js";
import { mountMap } from "./panels/map.js";
import { mountPad } from "./panels/pad.js";
import { mountProcedures } from "./panels/procedures.js";
import { mountSpeed } from "./panels/speed.js";
import { mountStatus } from "./panels/status.js";
import { mountSteering } from "./panels/steering.js";

/** @type {Record<string, import("./panel.js").Mount>} */
const PANELS = {
  banner: mountBanner,
  status: mountStatus,
  control: mountControl,
  estop: mountEstop,
  steering: mountSteering,
  compass: mountCompass,
  battery: mountBattery,
  speed: mountSpeed,
  pad: mountPad,
  map: mountMap,
  chart: mountChart,
  procedures: mountProcedures,
  log: mountLog,
};

/** The WebSocket beside the page: `ws` relative to its address. */
function socketUrl() {
  const url = new URL("ws", location.href);
  url.protocol = url.protocol === "https:" ? "wss:" : "ws:";
  url.hash = "";
  url.search = "";
  return url.href;
}

const store = new Store();
const link = new Link(store, socketUrl());
const commander = new Commander(store, link);
const context = { store, link, commander };
for (const container of document.querySelectorAll("[data-panel]")) {
  if (!(container instanceof HTMLElement)) continue;
  const name = container.dataset.panel ?? "";
  const mount = PANELS[name];
  if (mount === undefined) throw new Error(`index.html names an unknown panel "${name}"`);
  mount(container, context);
}
link.start();
