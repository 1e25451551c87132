// The drawings' palette and text: the colours every picture shares, SVG
// elements, text set as text (never as markup), the width text takes, and
// a drawing's root with the fills and arrowheads its marks use.

export const NS = "http://www.w3.org/2000/svg";
export const INK = "#1b1b1b";
export const MUTED = "#555";
export const EDGE = "#9a9a9a";
export const CANDIDATE = "#b35900"; // orange: apart from the policy's blue for colour-blind readers too
export const POLICY = "#0b5cad";
export const ROUTE = "#7db8ec";
export const ROUTE_FILL = "#e2effb";
export const DOOR = "#c4c4c4";
export const GRID_LINE = "#e3e3e3";
export const PALE = "#eef2f6";

let drawings = 0; // ids of patterns and markers are unique per drawing

/** A new SVG element `name` with `attributes`, appended to `parent` if given. */
export function el(name, attributes = {}, parent = null) {
  const node = document.createElementNS(NS, name);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, String(value));
  if (parent) parent.appendChild(node);
  return node;
}

/** The "you said not sure" mark: a diamond's outline centred on (x, y). */
export function notSureMark(x, y) {
  return `M${x} ${y - 6} L${x + 6} ${y} L${x} ${y + 6} L${x - 6} ${y} Z`;
}

/** A text `content` at (x, y): 12 px sans-serif ink unless `attributes` say otherwise. */
export function text(parent, x, y, content, attributes = {}) {
  const node = el("text", { x, y, "font-family": "sans-serif", "font-size": 12, fill: INK, ...attributes }, parent);
  node.textContent = content;
  return node;
}

/** A text with a white halo, readable over lines. */
export function haloText(parent, x, y, content, attributes = {}) {
  return text(parent, x, y, content, { stroke: "#fff", "stroke-width": 3, "stroke-linejoin": "round", "paint-order": "stroke", ...attributes });
}

let context = null;
/** The width of `content` in px, as the page's sans-serif draws it. */
export function measure(content, size, weight = "normal") {
  context ||= document.createElement("canvas").getContext("2d");
  context.font = `${weight} ${size}px sans-serif`;
  return context.measureText(content).width;
}

/** A drawing's root, titled, with its fills (walls, puddles) and arrowheads: {svg, refs}. */
export function svgRoot(width, height, title) {
  const id = `d${++drawings}`;
  const svg = el("svg", { xmlns: NS, viewBox: `0 0 ${width} ${height}`, width, height, role: "group", "aria-label": title, "data-width": width, "data-height": height });
  el("title", {}, svg).textContent = title;
  const defs = el("defs", {}, svg);
  const hatch = el("pattern", { id: `${id}-wall`, width: 6, height: 6, patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" }, defs);
  el("rect", { width: 6, height: 6, fill: "#555" }, hatch);
  el("line", { x1: 0, y1: 0, x2: 0, y2: 6, stroke: "#222", "stroke-width": 3 }, hatch);
  const water = el("pattern", { id: `${id}-puddle`, width: 8, height: 8, patternUnits: "userSpaceOnUse" }, defs);
  el("rect", { width: 8, height: 8, fill: "#cfe3f5" }, water);
  el("path", { d: "M0 4 Q2 2 4 4 T8 4", fill: "none", stroke: "#5b8fc7", "stroke-width": 1 }, water);
  const head = el("marker", { id: `${id}-head`, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 7, markerHeight: 7, markerUnits: "userSpaceOnUse", orient: "auto" }, defs);
  el("path", { d: "M0 0 L10 5 L0 10 z", fill: "#777" }, head);
  const policyHead = el("marker", { id: `${id}-policy-head`, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 11, markerHeight: 11, markerUnits: "userSpaceOnUse", orient: "auto" }, defs);
  el("path", { d: "M0 0 L10 5 L0 10 z", fill: POLICY }, policyHead);
  const refs = { wall: `url(#${id}-wall)`, puddle: `url(#${id}-puddle)`, head: `url(#${id}-head)`, policyHead: `url(#${id}-policy-head)` };
  return { svg, refs };
}
