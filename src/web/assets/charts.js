// The pictures of a scenario's answers so far, as SVG drawn for the width
// they are shown at (so their text stays 13 px at any width): questions per
// session in order of arrival with a moving mean, each candidate's share of
// yes answers, and the outcomes. Every picture has a title and a summary in
// words for screen readers; every text is set as text, never as markup.

import { CANDIDATE as ORANGE, GRID_LINE as GRID, INK, MUTED, PALE, POLICY as BLUE, el, text as drawnText } from "./palette.js";
import { short } from "./words.js";

const FONT = 13;

/** Sessions in the trailing window of the moving mean. */
export const WINDOW = 10;

let pictures = 0; // ids of titles are unique per picture

/** A text in the picture's font (its root's), 13 px. */
function text(parent, x, y, words, attributes = {}) {
  return drawnText(parent, x, y, words, { "font-family": "inherit", "font-size": FONT, ...attributes });
}

/** An SVG picture `width` wide: role img, named by its title, described by `summary`. */
function picture(width, height, title, summary) {
  pictures += 1;
  const svg = el("svg", { width, height, viewBox: `0 0 ${width} ${height}`, role: "img", "font-family": "system-ui, sans-serif", class: "chart" });
  const titleNode = el("title", { id: `chart-title-${pictures}` }, svg);
  titleNode.textContent = title;
  const description = el("desc", { id: `chart-desc-${pictures}` }, svg);
  description.textContent = summary;
  svg.setAttribute("aria-labelledby", `chart-title-${pictures} chart-desc-${pictures}`);
  return svg;
}

/** About the widest `words` can be at the picture's font size, in bold. */
function textWidth(words, size = FONT) {
  return words.length * size * 0.64;
}

/** `words` cut to fit `width`, with an ellipsis where cut. */
function fit(words, width) {
  if (textWidth(words) <= width) return words;
  const keep = Math.max(1, Math.floor(width / (FONT * 0.64)) - 1);
  return `${words.slice(0, keep)}\u2026`;
}

/** Round steps for an axis from 0 to at least `top`: [0, step, …, last]. */
function ticks(top, most = 5) {
  const span = Math.max(1, top);
  const raw = span / most;
  const power = 10 ** Math.floor(Math.log10(raw));
  const step = Math.max(1, [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw));
  const values = [];
  for (let v = 0; v < span + step; v += step) values.push(v);
  return values;
}

/** The mean of each session's last WINDOW sessions (itself included). */
export function movingMean(values, window = WINDOW) {
  const means = [];
  let sum = 0;
  values.forEach((value, i) => {
    sum += value;
    if (i >= window) sum -= values[i - window];
    means.push(sum / Math.min(i + 1, window));
  });
  return means;
}

/**
 * Questions asked in each finished session, in order of arrival (`counts`,
 * one number a session), a dot each, the moving mean as a line and the
 * expected number of questions (`expected`, or null) dashed.
 */
export function questionsChart(counts, width, expected = null) {
  const n = counts.length;
  const means = movingMean(counts);
  // A loop, not a spread: a study may have more sessions than a call takes arguments.
  const least = counts.reduce((a, b) => Math.min(a, b), Infinity);
  const most = counts.reduce((a, b) => Math.max(a, b), 0);
  const last = n ? means[n - 1] : null;
  const summary = n
    ? `${n} finished ${n === 1 ? "session" : "sessions"}; questions per session from ${least} to ${most}; the mean of the last ${Math.min(n, WINDOW)} is ${short(last)}${expected == null ? "" : `; expected ${short(expected)}`}.`
    : "No session has finished yet.";
  const height = 220;
  const svg = picture(width, height, `Questions per session, in order of arrival, with the mean of the last ${WINDOW}`, summary);
  svg.dataset.sessions = String(n);
  const left = 44;
  const right = 12;
  const inset = 10; // the first and last dots clear of the axis
  const top = 26;
  const bottom = 44;
  const plotW = Math.max(40, width - left - right);
  const plotH = height - top - bottom;
  const yTicks = ticks(Math.max(1, most, expected ?? 0), 4);
  const yMax = yTicks[yTicks.length - 1];
  const x = (i) => left + inset + (n <= 1 ? (plotW - 2 * inset) / 2 : (i / (n - 1)) * (plotW - 2 * inset));
  const y = (v) => top + plotH - (v / yMax) * plotH;
  for (const v of yTicks) {
    el("line", { x1: left, x2: left + plotW, y1: y(v), y2: y(v), stroke: GRID }, svg);
    text(svg, left - 6, y(v) + 4, String(v), { "text-anchor": "end", fill: MUTED });
  }
  text(svg, left, 14, "questions", { fill: MUTED });
  if (n) {
    text(svg, x(0), height - bottom + 18, "1", { "text-anchor": "middle", fill: MUTED });
    if (n > 1) text(svg, x(n - 1), height - bottom + 18, String(n), { "text-anchor": "middle", fill: MUTED });
  }
  text(svg, left + plotW / 2, height - 8, "sessions, in order of arrival", { "text-anchor": "middle", fill: MUTED });
  if (!n) text(svg, left + plotW / 2, top + plotH / 2 + 20, "No session has finished yet.", { "text-anchor": "middle", fill: MUTED });
  if (expected != null && Number.isFinite(expected)) {
    el("line", { x1: left, x2: left + plotW, y1: y(expected), y2: y(expected), stroke: ORANGE, "stroke-width": 1.5, "stroke-dasharray": "6 4", "data-line": "expected" }, svg);
  }
  const dots = el("g", { "data-layer": "sessions" }, svg);
  const columns = Math.max(1, Math.floor(plotW - 2 * inset));
  if (n <= columns) {
    counts.forEach((count, i) => {
      const dot = el("circle", { cx: x(i), cy: y(count), r: n > 200 ? 2.5 : 4.5, fill: BLUE, "fill-opacity": 0.7, "data-session": i + 1 }, dots);
      el("title", {}, dot).textContent = `Session ${i + 1}: ${count} ${count === 1 ? "question" : "questions"}`;
    });
  } else {
    // More sessions than pixels: one column of dots per pixel, a dot for
    // each number of questions its sessions were asked.
    for (let c = 0; c < columns; c++) {
      const from = Math.floor((c * n) / columns);
      const to = Math.floor(((c + 1) * n) / columns);
      for (const count of new Set(counts.slice(from, to))) {
        el("circle", { cx: x((from + to - 1) / 2), cy: y(count), r: 1.5, fill: BLUE, "fill-opacity": 0.7 }, dots);
      }
    }
  }
  if (n > 1) {
    const step = Math.max(1, Math.floor(n / columns));
    const shown = means.map((m, i) => [m, i]).filter(([, i]) => i % step === 0 || i === n - 1);
    el("polyline", { points: shown.map(([m, i]) => `${x(i)},${y(m)}`).join(" "), fill: "none", stroke: INK, "stroke-width": 2, "data-line": "mean" }, svg);
  }
  return svg;
}

/** The legend of the questions picture, as list items' [swatch, words]. */
export function questionsLegend(expected) {
  const entries = [[legendSwatch("dot"), "one finished session: how many questions it asked"], [legendSwatch("mean"), `the mean of the last ${WINDOW} sessions`]];
  if (expected != null && Number.isFinite(expected)) entries.push([legendSwatch("expected"), `the expected number of questions, with the prior new sessions start from: ${short(expected)}`]);
  return entries;
}

function legendSwatch(kind) {
  const svg = el("svg", { width: 26, height: 14, viewBox: "0 0 26 14", "aria-hidden": "true", focusable: "false" });
  if (kind === "dot") el("circle", { cx: 13, cy: 7, r: 4.5, fill: BLUE, "fill-opacity": 0.7 }, svg);
  if (kind === "mean") el("path", { d: "M2 7 L24 7", stroke: INK, "stroke-width": 2 }, svg);
  if (kind === "expected") el("path", { d: "M2 7 L24 7", stroke: ORANGE, "stroke-width": 1.5, "stroke-dasharray": "6 4" }, svg);
  if (kind === "yes") el("rect", { x: 4, y: 2, width: 18, height: 10, fill: BLUE }, svg);
  if (kind === "no") el("rect", { x: 4, y: 2, width: 18, height: 10, fill: ORANGE }, svg);
  return svg;
}

export { legendSwatch as swatch };

function percent(part, whole) {
  return whole ? `${Math.round((100 * part) / whole)}%` : "";
}

/**
 * Each candidate's answers: a bar split into yes (blue) and no (orange)
 * among the sessions that answered about it. `rows`: [{label, asked,
 * confirmed, denied}].
 */
export function candidatesChart(rows, width) {
  const rowH = 44;
  const height = Math.max(1, rows.length) * rowH + 8;
  const summary = rows.length
    ? rows.map((r) => (r.confirmed + r.denied ? `${r.label}: ${r.confirmed} of ${r.confirmed + r.denied} answers yes` : `${r.label}: no answer yet`)).join("; ")
    : "There are no candidates.";
  const svg = picture(width, height, "Each candidate: the share of answers that said yes", summary);
  const numbersW = 118;
  const barW = Math.max(60, width - numbersW - 8);
  rows.forEach((row, i) => {
    const top = i * rowH + 4;
    const group = el("g", { "data-candidate-bar": row.state ?? row.label }, svg);
    const label = text(group, 0, top + 14, fit(row.label, width), { "font-weight": 600 });
    if (label.textContent !== row.label) el("title", {}, label).textContent = row.label;
    const answered = row.confirmed + row.denied;
    const barTop = top + 21;
    el("rect", { x: 0, y: barTop, width: barW, height: 14, fill: PALE }, group);
    if (answered) {
      const yesW = (row.confirmed / answered) * barW;
      if (row.confirmed) el("rect", { x: 0, y: barTop, width: yesW, height: 14, fill: BLUE, "data-part": "yes" }, group);
      if (row.denied) el("rect", { x: yesW, y: barTop, width: barW - yesW, height: 14, fill: ORANGE, "data-part": "no" }, group);
    }
    const words = answered ? `${percent(row.confirmed, answered)} yes (${row.confirmed} of ${answered})` : "no answers yet";
    text(group, barW + 8, barTop + 12, words, { fill: answered ? INK : MUTED });
  });
  return svg;
}

/** Finished sessions by outcome: achievable (blue) and infeasible (orange) bars. */
export function outcomesChart(outcomes, width) {
  const achievable = outcomes?.achievable ?? 0;
  const infeasible = outcomes?.infeasible ?? 0;
  const total = achievable + infeasible;
  const summary = total
    ? `Of ${total} finished ${total === 1 ? "session" : "sessions"}, ${achievable} found a route that passes every place wanted and ${infeasible} did not.`
    : "No session has finished yet.";
  const svg = picture(width, 96, "Outcomes of the finished sessions", summary);
  const rows = [
    ["achievable", achievable, BLUE, "achievable"],
    ["infeasible", infeasible, ORANGE, "infeasible"],
  ];
  const numbersW = 96;
  const barW = Math.max(60, width - numbersW - 8);
  rows.forEach(([words, count, colour, kind], i) => {
    const top = i * 46 + 4;
    const group = el("g", { "data-outcome": kind }, svg);
    text(group, 0, top + 14, fit(words, width), { "font-weight": 600 });
    el("rect", { x: 0, y: top + 21, width: barW, height: 14, fill: PALE }, group);
    if (count) el("rect", { x: 0, y: top + 21, width: (count / total) * barW, height: 14, fill: colour }, group);
    text(group, barW + 8, top + 33, total ? `${count} (${percent(count, total)})` : "0", {});
  });
  return svg;
}

/** A probability as a small bar with its number: for the prior's table. */
export function probabilityBar(p) {
  const svg = el("svg", { width: 60, height: 12, viewBox: "0 0 60 12", "aria-hidden": "true", focusable: "false", class: "bar" });
  el("rect", { x: 0, y: 1, width: 60, height: 10, fill: PALE }, svg);
  el("rect", { x: 0, y: 1, width: Math.max(0, Math.min(1, p)) * 60, height: 10, fill: BLUE }, svg);
  return svg;
}

/**
 * One row a condition: its name, a bar `draw(group, condition, barTop,
 * barW)` fills, and beside the bar the words `said(condition)` gives
 * ([words, muted]), the bars as wide as the widest words leave room for.
 */
function conditionRows(conditions, width, title, summary, said, draw) {
  const rowH = 44;
  const height = Math.max(1, conditions.length) * rowH + 8;
  const svg = picture(width, height, title, summary);
  const widest = Math.max(0, ...conditions.map((c) => textWidth(said(c)[0])));
  const barW = Math.max(60, width - Math.min(widest + 8, width * 0.6));
  conditions.forEach((condition, i) => {
    const top = i * rowH + 4;
    const group = el("g", { "data-condition": condition.name }, svg);
    const label = text(group, 0, top + 14, fit(condition.name, width), { "font-weight": 600 });
    if (label.textContent !== condition.name) el("title", {}, label).textContent = condition.name;
    const barTop = top + 21;
    el("rect", { x: 0, y: barTop, width: barW, height: 14, fill: PALE }, group);
    draw(group, condition, barTop, barW);
    const [words, muted] = said(condition);
    // A pixel to spare: the widest words fit exactly, give or take rounding.
    text(group, barW + 8, barTop + 12, fit(words, width - barW - 7), muted ? { fill: MUTED } : {});
  });
  return svg;
}

/**
 * Questions per finished session of each condition: its mean as a dot on
 * a shared axis, with the 95% interval of the mean drawn across it.
 * `conditions`: the scenario's `stats.conditions`.
 */
export function conditionQuestionsChart(conditions, width) {
  const top = Math.max(1, ...conditions.flatMap((c) => [c.questions?.mean ?? 0, c.questions?.ci95?.[1] ?? 0]));
  const summary = conditions.map((c) => {
    const q = c.questions || {};
    if (q.mean == null) return `${c.name}: no finished session yet`;
    return `${c.name}: ${short(q.mean)} questions on average${q.ci95 ? ` (95% interval ${short(q.ci95[0])} to ${short(q.ci95[1])})` : ""}, ${c.finished} finished`;
  }).join("; ");
  const said = (c) => {
    const q = c.questions || {};
    if (q.mean == null) return ["none finished yet", true];
    return [q.ci95 ? `${short(q.mean)} (${short(q.ci95[0])} to ${short(q.ci95[1])})` : `${short(q.mean)} (one person)`, false];
  };
  return conditionRows(conditions, width, "Questions per person in each condition, with the 95% interval of the mean", summary, said, (group, condition, barTop, barW) => {
    const q = condition.questions || {};
    if (q.mean == null) return;
    const x = (v) => (Math.max(0, v) / top) * barW;
    if (q.ci95) {
      const [low, high] = q.ci95;
      el("line", { x1: x(low), x2: x(high), y1: barTop + 7, y2: barTop + 7, stroke: INK, "stroke-width": 2, "data-part": "interval" }, group);
      for (const end of [low, high]) el("line", { x1: x(end), x2: x(end), y1: barTop + 2, y2: barTop + 12, stroke: INK, "stroke-width": 2 }, group);
    }
    el("circle", { cx: x(q.mean), cy: barTop + 7, r: 5, fill: BLUE, "data-part": "mean" }, group);
  });
}

/** The median time to answer a question in each condition, as bars. */
export function conditionTimesChart(conditions, width) {
  const seconds = (c) => (c.response_ms?.median == null ? null : c.response_ms.median / 1000);
  const top = Math.max(0.001, ...conditions.map((c) => seconds(c) ?? 0));
  const summary = conditions.map((c) => (seconds(c) == null ? `${c.name}: no timed answer yet` : `${c.name}: ${short(seconds(c))} seconds`)).join("; ");
  const said = (c) => (seconds(c) == null ? ["no timed answer yet", true] : [`${short(seconds(c))} s`, false]);
  return conditionRows(conditions, width, "The median time to answer a question in each condition", summary, said, (group, condition, barTop, barW) => {
    const s = seconds(condition);
    if (s != null) el("rect", { x: 0, y: barTop, width: (s / top) * barW, height: 14, fill: BLUE, "data-part": "median" }, group);
  });
}

/** Each condition's finished sessions by outcome: achievable (blue) and infeasible (orange). */
export function conditionOutcomesChart(conditions, width) {
  const counts = (c) => [c.outcomes?.achievable ?? 0, c.outcomes?.infeasible ?? 0];
  const summary = conditions.map((c) => {
    const [yes, no] = counts(c);
    return yes + no ? `${c.name}: ${yes} achievable, ${no} infeasible` : `${c.name}: none finished yet`;
  }).join("; ");
  const said = (c) => {
    const [achievable, infeasible] = counts(c);
    const total = achievable + infeasible;
    return total ? [`${percent(achievable, total)} achievable (${achievable} of ${total})`, false] : ["none finished yet", true];
  };
  return conditionRows(conditions, width, "Outcomes of the finished sessions in each condition", summary, said, (group, condition, barTop, barW) => {
    const [achievable, infeasible] = counts(condition);
    const total = achievable + infeasible;
    if (!total) return;
    const yesW = (achievable / total) * barW;
    if (achievable) el("rect", { x: 0, y: barTop, width: yesW, height: 14, fill: BLUE, "data-part": "achievable" }, group);
    if (infeasible) el("rect", { x: yesW, y: barTop, width: barW - yesW, height: 14, fill: ORANGE, "data-part": "infeasible" }, group);
  });
}
