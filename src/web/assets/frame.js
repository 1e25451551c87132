// A frame for a drawing: the SVG always exactly as wide as the frame, its
// viewBox scaled to fit, with zoom (buttons, Ctrl + wheel, pinch), pan
// (drag, arrow keys) and "Whole model". A drawing too wide to read when
// scaled down starts zoomed to a readable size, centred on its focus (the
// open question, or the start), so nothing needs sideways scrolling.

import { el } from "./palette.js";

const READABLE = 0.8; // the smallest scale at which a drawing starts
const LABELS_LEGIBLE = 0.45; // below this scale edge labels are hidden (not in downloads)
const WHOLE_LEGIBLE = 0.5; // below this a drawing is not shown whole at first
const LARGEST_FIT = 1.5; // a small drawing is scaled up to fill its frame, up to this
const MOST = 3;
const STEP = 1.4;
const PAD = 12; // room kept round the drawing's ink, labels included

/** The box of everything drawn in `svg` (texts included), padded; at least its declared size. */
function contentBounds(svg, meta) {
  let [x0, y0, x1, y1] = [0, 0, meta.width, meta.height];
  try {
    const b = svg.getBBox();
    if (b.width > 0 || b.height > 0) {
      x0 = Math.min(x0, b.x);
      y0 = Math.min(y0, b.y);
      x1 = Math.max(x1, b.x + b.width);
      y1 = Math.max(y1, b.y + b.height);
    }
  } catch { /* not rendered: the declared size */ }
  return { x: x0 - PAD, y: y0 - PAD, w: x1 - x0 + 2 * PAD, h: y1 - y0 + 2 * PAD };
}

/** The boxes of the drawn states, to keep whole at the frame's edges. */
function stateBoxes(svg) {
  const boxes = [];
  for (const group of svg.querySelectorAll("[data-state]:not([data-badge])")) {
    try {
      const b = group.getBBox();
      if (b.width > 0) boxes.push(b);
    } catch { /* not rendered */ }
  }
  return boxes;
}

/** The padded box of the states of `route` (ids) and the route between them, or null. */
function routeBounds(svg, route) {
  if (!Array.isArray(route) || route.length === 0) return null;
  const ids = new Set(route);
  let box = null;
  const nodes = [...svg.querySelectorAll("[data-state]:not([data-badge])")].filter((g) => ids.has(g.getAttribute("data-state")));
  for (const node of [...nodes, ...svg.querySelectorAll("[data-route]")]) {
    try {
      const b = node.getBBox();
      if (!(b.width > 0 || b.height > 0)) continue;
      box = box ? {
        x0: Math.min(box.x0, b.x), y0: Math.min(box.y0, b.y),
        x1: Math.max(box.x1, b.x + b.width), y1: Math.max(box.y1, b.y + b.height),
      } : { x0: b.x, y0: b.y, x1: b.x + b.width, y1: b.y + b.height };
    } catch { /* not rendered */ }
  }
  return box && { x: box.x0 - PAD, y: box.y0 - PAD, w: box.x1 - box.x0 + 2 * PAD, h: box.y1 - box.y0 + 2 * PAD };
}

function button(parent, label, text) {
  const node = document.createElement("button");
  node.type = "button";
  node.setAttribute("aria-label", label);
  node.title = label;
  node.textContent = text;
  parent.appendChild(node);
  return node;
}

export class Frame {
  /** `host`: an element the frame fills (its toolbar, then its viewport). */
  constructor(host) {
    this.host = host;
    host.classList.add("frame");
    this.toolbar = document.createElement("div");
    this.toolbar.className = "frame-tools";
    this.zoomIn = button(this.toolbar, "Zoom in", "+");
    this.zoomOut = button(this.toolbar, "Zoom out", "\u2212");
    this.whole = button(this.toolbar, "Show the whole model", "Whole model");
    this.hint = document.createElement("span");
    this.hint.className = "hint";
    this.toolbar.appendChild(this.hint);
    this.viewport = document.createElement("div");
    this.viewport.className = "viewport";
    host.replaceChildren(this.toolbar, this.viewport);
    this.svg = null;
    this.key = null;
    this.zoomIn.addEventListener("click", () => this.zoomBy(STEP));
    this.zoomOut.addEventListener("click", () => this.zoomBy(1 / STEP));
    this.whole.addEventListener("click", () => this.showWhole());
    this.listen();
    if (typeof ResizeObserver === "function") {
      let width = 0;
      new ResizeObserver(() => {
        const now = this.viewport.clientWidth;
        if (this.svg && now && Math.abs(now - width) > 0.5) {
          width = now;
          this.layout();
        }
      }).observe(this.viewport);
    }
  }

  /** Shows something that is not a drawing (a note, a list): no zoom. */
  showElement(element) {
    this.svg = null;
    this.key = null;
    this.toolbar.hidden = true;
    this.viewport.classList.remove("pannable");
    this.viewport.replaceChildren(element);
  }

  /**
   * Shows `svg` of content size `meta.width` x `meta.height` (user units).
   * The same `key` as before keeps the zoom and the place (kept inside the
   * drawing should its size have changed); `meta.focus`
   * ({x, y} or null) is brought into view when it is outside it. With
   * `meta.whole`, a new view starts with the whole width in view where its
   * words stay legible (its route whole, given `meta.route`); with
   * `meta.overview`, the whole drawing however small.
   */
  show(svg, meta, key) {
    const same = key != null && key === this.key && this.meta;
    this.svg = svg;
    this.meta = meta;
    this.key = key;
    this.toolbar.hidden = false;
    this.viewport.replaceChildren(svg);
    this.viewport.classList.add("pannable");
    this.bounds = contentBounds(svg, meta);
    this.boxes = stateBoxes(svg);
    this.routeBox = meta.whole ? routeBounds(svg, meta.route) : null;
    if (!same) {
      this.scale = null; // chosen by layout
      const box = this.routeBox;
      this.centre = box ? { x: box.x + box.w / 2, y: box.y + box.h / 2 }
        : meta.focus ? { ...meta.focus } : { x: this.bounds.x + this.bounds.w / 2, y: this.bounds.y + this.bounds.h / 2 };
      this.height = null;
      this.fresh = true;
    }
    this.layout();
    if (same && meta.focus) this.reveal(meta.focus);
  }

  width() {
    return Math.max(1, this.viewport.clientWidth || this.host.clientWidth || 320);
  }

  /** The scales: the one that shows the whole width, and the least. */
  scales() {
    const { w: width, h: height } = this.bounds;
    const fitWidth = Math.min(LARGEST_FIT, this.width() / width);
    const least = Math.min(fitWidth, (this.height || height * fitWidth) / height);
    return { fitWidth, least };
  }

  layout() {
    if (!this.svg) return;
    const { h: height } = this.bounds;
    const { fitWidth } = this.scales();
    if (this.scale == null) {
      // The whole width where its words stay legible, else a readable part;
      // an outcome shows its whole route however small (zoom brings it close).
      const route = this.routeBox && Math.min(LARGEST_FIT, this.width() / this.routeBox.w);
      this.scale = this.meta.overview ? fitWidth
        : route && fitWidth < WHOLE_LEGIBLE ? route
        : this.meta.whole && fitWidth >= WHOLE_LEGIBLE ? fitWidth : Math.max(fitWidth, READABLE);
    }
    if (this.height == null) {
      const most = Math.max(240, Math.round(window.innerHeight * 0.7));
      this.height = Math.max(80, Math.min(most, Math.ceil(height * this.scale)));
    }
    const { least } = this.scales();
    this.scale = Math.min(MOST, Math.max(least, this.scale));
    this.apply();
    if (this.fresh) {
      this.fresh = false;
      this.settle();
    }
  }

  /**
   * A first view narrower than the drawing: led by the focus where asked
   * (`meta.lead`, the route's start at the left), and moved a little so
   * that no state is cut at the left or right edge while the focus stays in view.
   */
  settle() {
    const viewW = this.width() / this.scale;
    if (viewW >= this.bounds.w - 0.5) return;
    const focus = this.meta.focus;
    if (this.routeBox) return; // the whole route is in view, centred
    const holding = (p) => (b) => p && p.x >= b.x && p.x <= b.x + b.width && p.y >= b.y && p.y <= b.y + b.height;
    const own = focus ? this.boxes.find(holding(focus)) : null;
    if (this.meta.lead && own) {
      this.centre.x = own.x - PAD + viewW / 2;
      this.apply();
    }
    const cuts = (left) => this.boxes.filter((b) => (b.x < left && b.x + b.width > left) || (b.x < left + viewW && b.x + b.width > left + viewW)).length;
    const left = this.centre.x - viewW / 2;
    if (!cuts(left)) return;
    const shifts = [];
    for (const b of this.boxes) {
      // Each edge just before or after a state.
      for (const edge of [b.x - 4, b.x + b.width + 4]) shifts.push(edge - left, edge - viewW - left);
    }
    const seen = (l) => !focus || !own ? true : own.x >= l && own.x + own.width <= l + viewW;
    const fits = (l) => l >= this.bounds.x - 0.5 && l + viewW <= this.bounds.x + this.bounds.w + 0.5;
    const best = shifts
      .filter((d) => Math.abs(d) < viewW / 2 && fits(left + d) && seen(left + d))
      .sort((a, b) => cuts(left + a) - cuts(left + b) || Math.abs(a) - Math.abs(b))[0];
    if (best !== undefined && cuts(left + best) < cuts(left)) {
      this.centre.x = left + best + viewW / 2;
      this.apply();
    }
  }

  /** Sets the viewBox from the scale and centre, kept inside the content. */
  apply() {
    const { x: bx, y: by, w: width, h: height } = this.bounds;
    const pixels = this.width();
    const viewW = pixels / this.scale;
    const viewH = this.height / this.scale;
    const clamp = (centre, view, start, content) => (view >= content ? start + content / 2 : Math.min(start + content - view / 2, Math.max(start + view / 2, centre)));
    this.centre = { x: clamp(this.centre.x, viewW, bx, width), y: clamp(this.centre.y, viewH, by, height) };
    const x = this.centre.x - viewW / 2;
    const y = this.centre.y - viewH / 2;
    this.svg.setAttribute("width", String(pixels));
    this.svg.setAttribute("height", String(this.height));
    this.svg.setAttribute("viewBox", `${x} ${y} ${viewW} ${viewH}`);
    const { least } = this.scales();
    this.zoomOut.disabled = this.scale <= least + 1e-9;
    this.zoomIn.disabled = this.scale >= MOST - 1e-9;
    // Too small to read, edge labels would only blur into each other.
    const low = this.scale < LABELS_LEGIBLE;
    if (low) this.svg.setAttribute("data-detail", "low");
    else this.svg.removeAttribute("data-detail");
    // A touch screen has no wheel to hold Ctrl over.
    const touch = matchMedia("(pointer: coarse)").matches;
    const zoom = touch ? "pinch or use + and \u2212 to zoom" : "Ctrl + wheel or pinch to zoom";
    this.hint.textContent = `Drag to move; ${zoom}.${low ? " Zoom in to read the actions." : ""}`;
    const moves = viewW < width - 0.5 || viewH < height - 0.5;
    this.svg.style.touchAction = moves ? "none" : "pan-y";
    this.svg.style.cursor = moves ? "grab" : "";
  }

  /** Zooms by `factor` keeping the content under `at` (px in the viewport) still. */
  zoomBy(factor, at = null) {
    if (!this.svg) return;
    const pixels = this.width();
    const point = at || { x: pixels / 2, y: this.height / 2 };
    const before = this.scale;
    const { least } = this.scales();
    const after = Math.min(MOST, Math.max(least, before * factor));
    // The content point under `point` stays there.
    const cx = this.centre.x + (point.x - pixels / 2) / before;
    const cy = this.centre.y + (point.y - this.height / 2) / before;
    this.scale = after;
    this.centre = { x: cx - (point.x - pixels / 2) / after, y: cy - (point.y - this.height / 2) / after };
    this.apply();
  }

  showWhole() {
    if (!this.svg) return;
    this.scale = this.scales().least;
    this.centre = { x: this.bounds.x + this.bounds.w / 2, y: this.bounds.y + this.bounds.h / 2 };
    this.apply();
  }

  /** Moves the view by (dx, dy) pixels. */
  panBy(dx, dy) {
    this.centre = { x: this.centre.x - dx / this.scale, y: this.centre.y - dy / this.scale };
    this.apply();
  }

  /** Brings content point `p` into view when it is outside (or near the edge). */
  reveal(p, margin = 40) {
    if (!this.svg) return;
    const viewW = this.width() / this.scale;
    const viewH = this.height / this.scale;
    const m = Math.min(margin, viewW / 4, viewH / 4);
    const inside = Math.abs(p.x - this.centre.x) <= viewW / 2 - m && Math.abs(p.y - this.centre.y) <= viewH / 2 - m;
    if (!inside) {
      this.centre = { x: p.x, y: p.y };
      this.apply();
    }
  }

  listen() {
    const viewport = this.viewport;
    const pointers = new Map();
    let dragged = false;
    let pinch = null;
    const local = (event) => {
      const box = viewport.getBoundingClientRect();
      return { x: event.clientX - box.left, y: event.clientY - box.top };
    };
    viewport.addEventListener("pointerdown", (event) => {
      if (!this.svg || (event.pointerType === "mouse" && event.button !== 0)) return;
      pointers.set(event.pointerId, { start: local(event), last: local(event), captured: false });
      dragged = false;
      if (pointers.size === 2) {
        const [a, b] = [...pointers.values()];
        pinch = { distance: Math.hypot(a.last.x - b.last.x, a.last.y - b.last.y) || 1 };
      }
    });
    viewport.addEventListener("pointermove", (event) => {
      const pointer = pointers.get(event.pointerId);
      if (!pointer || !this.svg) return;
      const now = local(event);
      if (!pointer.captured && Math.hypot(now.x - pointer.start.x, now.y - pointer.start.y) > 4) {
        pointer.captured = true;
        dragged = true;
        viewport.setPointerCapture?.(event.pointerId);
      }
      if (pointers.size === 2 && pinch) {
        pointer.last = now;
        const [a, b] = [...pointers.values()];
        const distance = Math.hypot(a.last.x - b.last.x, a.last.y - b.last.y) || 1;
        this.zoomBy(distance / pinch.distance, { x: (a.last.x + b.last.x) / 2, y: (a.last.y + b.last.y) / 2 });
        pinch.distance = distance;
        return;
      }
      if (pointer.captured) {
        this.panBy(now.x - pointer.last.x, now.y - pointer.last.y);
        event.preventDefault();
      }
      pointer.last = now;
    });
    const end = (event) => {
      pointers.delete(event.pointerId);
      if (pointers.size < 2) pinch = null;
    };
    viewport.addEventListener("pointerup", end);
    viewport.addEventListener("pointercancel", end);
    // A drag is not a click on what it started on.
    viewport.addEventListener("click", (event) => {
      if (dragged) {
        event.stopPropagation();
        event.preventDefault();
        dragged = false;
      }
    }, true);
    viewport.addEventListener("wheel", (event) => {
      if (!this.svg || !(event.ctrlKey || event.metaKey)) return;
      event.preventDefault();
      this.zoomBy(Math.exp(-event.deltaY * 0.0025), local(event));
    }, { passive: false });
    viewport.addEventListener("keydown", (event) => {
      if (!this.svg) return;
      const moves = { ArrowLeft: [60, 0], ArrowRight: [-60, 0], ArrowUp: [0, 60], ArrowDown: [0, -60] }[event.key];
      if (moves) {
        event.preventDefault();
        this.panBy(...moves);
      } else if (event.key === "+" || event.key === "=") {
        this.zoomBy(STEP);
      } else if (event.key === "-") {
        this.zoomBy(1 / STEP);
      }
    });
    // Whatever gets keyboard focus in the drawing is brought into view.
    viewport.addEventListener("focusin", (event) => {
      const id = event.target?.dataset?.state;
      const at = id != null ? this.meta?.centres?.get(id) : null;
      if (at) this.reveal(at);
    });
  }

  /**
   * The whole drawing as a standalone SVG document (for "Download SVG"),
   * with `legend` ([[swatch svg, words]]) below it: a file read on its own
   * says what its marks mean.
   */
  standalone(legend = []) {
    if (!this.svg) return null;
    const copy = this.svg.cloneNode(true);
    const { x, y, w, h } = this.bounds;
    const key = legendBlock(legend, x, y + h, w);
    if (key.node) copy.appendChild(key.node);
    const width = Math.max(w, key.w);
    const height = h + key.h;
    copy.setAttribute("viewBox", `${x} ${y} ${width} ${height}`);
    copy.setAttribute("width", String(Math.ceil(width)));
    copy.setAttribute("height", String(Math.ceil(height)));
    copy.removeAttribute("style");
    copy.removeAttribute("data-detail");
    return new XMLSerializer().serializeToString(copy);
  }
}

/** Characters in a legend line of a downloaded drawing before it wraps. */
const LEGEND_LINE = 72;

/**
 * The legend as SVG, at (`x`, `top`) under a drawing `w` wide: a swatch
 * and its words per entry, wrapped, scaled so that it spans the drawing's
 * width however large (and stays legible however small) the drawing is.
 * Its node (none without entries) and the width and height it takes.
 */
function legendBlock(entries, x, top, w) {
  if (!entries.length) return { node: null, w: 0, h: 0 };
  const scale = Math.max(1, w / 560);
  const [font, line, pad, indent] = [13 * scale, 17 * scale, 12 * scale, 42 * scale];
  const node = el("g", { "data-legend": "" });
  let at = top + pad;
  for (const [swatch, words] of entries) {
    const mark = swatch.cloneNode(true);
    for (const [key, value] of Object.entries({ x: x + pad, y: at, width: 34 * scale, height: 22 * scale })) mark.setAttribute(key, String(value));
    node.appendChild(mark);
    const text = el("text", { "font-family": "sans-serif", "font-size": font, fill: "#222" }, node);
    const lines = wrap(words, LEGEND_LINE);
    lines.forEach((words, i) => {
      el("tspan", { x: x + pad + indent, y: at + 15 * scale + i * line }, text).textContent = words;
    });
    at += Math.max(22 * scale, lines.length * line) + 6 * scale;
  }
  return { node, w: pad + indent + LEGEND_LINE * 7 * scale + pad, h: at - top + pad };
}

/** `words` in lines of at most `width` characters, broken at spaces. */
function wrap(words, width) {
  const lines = [];
  let current = "";
  for (const word of words.split(/\s+/).filter(Boolean)) {
    if (current && current.length + 1 + word.length > width) {
      lines.push(current);
      current = word;
    } else {
      current = current ? `${current} ${word}` : word;
    }
  }
  if (current) lines.push(current);
  return lines;
}
