// What every panel gets, and small DOM helpers. A panel is a function
// `mount(container, context)`: it builds its own content inside `container`, subscribes
// to the store, and talks to the vehicle only through the commander. Panels never
// import each other.

/**
 * @typedef {{
 *   store: import("./store.js").Store,
 *   commander: import("./commander.js").Commander,
 *   link: import("./link.js").Link,
 * }} PanelContext
 * @typedef {(container: HTMLElement, context: PanelContext) => void} Mount
 */

/**
 * Creates an element with attributes (`class`, `data-*`, `aria-*`, … as strings) and
 * children.
 * @template {keyof HTMLElementTagNameMap} K
 * @param {K} tag
 * @param {Record<string, string>} [attrs]
 * @param {(Node | string)[]} [children]
 * @returns {HTMLElementTagNameMap[K]}
 */
export function h(tag, attrs = {}, children = []) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) node.setAttribute(key, value);
  for (const child of children) node.append(child);
  return node;
}

/**
 * Sets `data-*` attributes from numbers (full precision, empty when none), so tests and
 * assistive tools read exactly what is drawn.
 * @param {HTMLElement} node
 * @param {Record<string, number | string | boolean | null | undefined>} values
 */
export function setData(node, values) {
  for (const [key, value] of Object.entries(values)) {
    node.dataset[key] = value === null || value === undefined ? "" : String(value);
  }
}

/**
 * A panel's title bar.
 * @param {string} title
 */
export function heading(title) {
  return h("h2", { class: "panel-title" }, [title]);
}
