// The web page (docs/api.md, The web page) end to end in Debian's chromium, headless,
// against the real binary: `node tests/browser/run.mjs target/debug/implicit-goals`.
// Each test saves a screenshot under target/browser/. One file, because
// one chromium (seconds to start) serves every test, each in a context of
// its own; the tests follow the page's parts in order (start, session,
// drawing, scenario, participant).
import { test, after } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdirSync, mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { createServer } from "node:net";
import { chromium } from "playwright-core";

const binary = resolve(process.argv[2] || "target/debug/implicit-goals");
const shots = resolve("target/browser");
const repository = resolve(new URL("../..", import.meta.url).pathname);
mkdirSync(shots, { recursive: true });

async function freePort() {
  return new Promise((done) => {
    const server = createServer();
    server.listen(0, "127.0.0.1", () => {
      const { port } = server.address();
      server.close(() => done(port));
    });
  });
}

const servers = [];
async function startService(extra = []) {
  const port = await freePort();
  const dir = mkdtempSync(join(tmpdir(), "implicit-goals-browser-"));
  const child = spawn(binary, ["serve", "--addr", `127.0.0.1:${port}`, "--database", join(dir, "s.db"), ...extra], { stdio: "ignore" });
  servers.push(child);
  const base = `http://127.0.0.1:${port}`;
  for (let i = 0; i < 100; i++) {
    try {
      if ((await fetch(`${base}/readyz`)).ok) return base;
    } catch { /* not yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error("the service did not start");
}

const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--disable-background-networking"],
});
after(async () => {
  await browser.close();
  for (const child of servers) child.kill();
});

async function open(base, viewport = { width: 1440, height: 900 }) {
  const context = await browser.newContext({ viewport });
  const page = await context.newPage();
  const problems = [];
  page.on("pageerror", (error) => problems.push(error.message));
  page.on("console", (message) => { if (message.type() === "error") problems.push(message.text()); });
  await page.goto(`${base}/`);
  return { page, problems };
}

/** Answers every question with `yes` (buttons and keys in turn) until the outcome shows. */
/** Answers every question (`#yes`, or `#no` with `button`), every other one
 * by the `n` key with `byKey`, until the outcome; returns how many. */
async function answerAll(page, byKey = false, button = "#yes") {
  for (let asked = 0; asked < 20; asked++) {
    await page.waitForSelector("#question-panel:not([hidden]), #outcome-panel:not([hidden])");
    if (await page.isVisible("#outcome-panel")) return asked;
    const question = await page.textContent("#question");
    if (byKey && asked % 2 === 1) await page.keyboard.press("n");
    else await page.click(button);
    await page.waitForFunction((q) => document.querySelector("#question").textContent !== q || !document.querySelector("#outcome-panel").hidden, question);
  }
  throw new Error("too many questions");
}

// A small model as PRISM exports it (`-exportmodel out.all`): states named by
// their valuations, which hold commas; two human models, one road each.
const PRISM_STA = "(x,y)\n0:(0,0)\n1:(1,0)\n2:(0,1)\n3:(1,1)\n4:(2,0)\n";
const PRISM_LAB = '0="init" 1="deadlock" 2="goal"\n0: 0\n4: 2\n';
const prism = (tra, name) => ({ prism: { tra, lab: PRISM_LAB, sta: PRISM_STA }, ...(name ? { name } : {}) });
const PRISM = {
  robot: prism("5 6 7\n0 0 1 0.9 east\n0 0 0 0.1 east\n0 1 2 1 north\n1 0 4 1 east\n2 0 3 1 east\n3 0 4 1 east\n4 0 4 1\n"),
  humans: [
    prism("5 3 3\n0 0 1 1 east\n1 0 4 1 east\n4 0 4 1\n", "the low road"),
    prism("5 4 4\n0 0 2 1 north\n2 0 3 1 east\n3 0 4 1 east\n4 0 4 1\n", "the high road"),
  ],
};

/** Starts a session on `model` (museum, grid: the picker; prism: the model above; any other: files from examples/). */
async function startModel(page, model) {
  if (model === "museum" || model === "grid") {
    await page.selectOption("#example", model);
  } else if (model === "prism") {
    await page.selectOption("#example", "files");
    await page.setInputFiles("#robot-file", { name: "robot.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(PRISM.robot)) });
    await page.setInputFiles("#humans-file", { name: "humans.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(PRISM.humans)) });
  } else {
    await page.selectOption("#example", "files");
    for (const [input, name] of [["#robot-file", "robot.json"], ["#humans-file", "humans.json"]]) {
      const buffer = readFileSync(join(repository, "examples", model, name));
      await page.setInputFiles(input, { name, mimeType: "application/json", buffer });
    }
  }
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden]), #outcome-panel:not([hidden])");
}

/** Drops JSON files ([name, value] pairs, in that order) on the page, as a person dragging them would. */
async function drop(page, files) {
  const transfer = await page.evaluateHandle((named) => {
    const dropped = new DataTransfer();
    for (const [name, content] of named) dropped.items.add(new File([content], name, { type: "application/json" }));
    return dropped;
  }, files.map(([name, value]) => [name, JSON.stringify(value)]));
  await page.dispatchEvent("body", "drop", { dataTransfer: transfer });
}

const sessionId = (page) => page.evaluate(() => location.hash.split("/").pop());

async function api(base, path, body) {
  const response = await fetch(`${base}${path}`, body === undefined ? {} : { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body) });
  return response.json();
}

/**
 * What a person would trip on in the drawing now: texts over texts or over
 * marks, numbers with more than 3 significant digits, marks beside their
 * state, a drawing wider than its frame or the page, the asked candidate
 * out of sight. An empty list when there is none.
 */
async function drawingProblems(page) {
  return page.evaluate(() => {
    const problems = [];
    const frame = document.querySelector("#drawing .viewport");
    const svg = frame.querySelector("svg");
    if (!svg) return ["nothing is drawn"];
    const box = (node) => node.getBBox();
    const overlap = (a, b) => Math.min(a.x + a.width, b.x + b.width) - Math.max(a.x, b.x) > 0.5 && Math.min(a.y + a.height, b.y + b.height) - Math.max(a.y, b.y) > 0.5;
    const texts = [...svg.querySelectorAll("text")].filter((t) => t.textContent.trim());
    const boxes = texts.map(box);
    for (let i = 0; i < texts.length; i++) {
      for (let j = i + 1; j < texts.length; j++) {
        if (overlap(boxes[i], boxes[j])) problems.push(`"${texts[i].textContent}" overlaps "${texts[j].textContent}"`);
      }
    }
    for (const mark of svg.querySelectorAll("[data-mark=yes], [data-mark=no], [data-mark=unachievable], [data-door]")) {
      const b = box(mark);
      texts.forEach((t, i) => { if (overlap(boxes[i], b)) problems.push(`"${t.textContent}" is drawn over a mark`); });
    }
    const significant = (token) => {
      const mantissa = token.toLowerCase().split("e")[0];
      let digits = mantissa.replace(".", "").replace(/^0+/, "");
      if (!mantissa.includes(".")) digits = digits.replace(/0+$/, "");
      return digits.length;
    };
    for (const t of texts) {
      for (const token of t.textContent.match(/\d+(?:\.\d+)?(?:e[-+]?\d+)?/gi) || []) {
        if (significant(token) > 3) problems.push(`"${t.textContent}" has a number with more than 3 significant digits`);
      }
    }
    // Every mark sits on its own state.
    for (const mark of svg.querySelectorAll("[data-mark]")) {
      const state = mark.closest("[data-state]");
      const shape = state?.querySelector("rect");
      if (!shape) { problems.push(`a ${mark.dataset.mark} mark outside any state`); continue; }
      const m = mark.getBoundingClientRect();
      const s = shape.getBoundingClientRect();
      const [cx, cy] = [m.x + m.width / 2, m.y + m.height / 2];
      if (cx < s.x || cx > s.x + s.width || cy < s.y || cy > s.y + s.height) problems.push(`the ${mark.dataset.mark} mark of ${state.dataset.state} is beside it`);
    }
    // Edge labels stay off the states and their marks.
    const states = [...svg.querySelectorAll("[data-state]")].map((g) => [g.dataset.state, g.getBoundingClientRect()]);
    for (const t of svg.querySelectorAll("[data-layer=labels] text")) {
      const r = t.getBoundingClientRect();
      if (!r.width) continue;
      for (const [state, b] of states) {
        if (Math.min(r.right, b.right) - Math.max(r.left, b.left) > 0.5 && Math.min(r.bottom, b.bottom) - Math.max(r.top, b.top) > 0.5) problems.push(`"${t.textContent}" is drawn over the state ${state}`);
      }
    }
    const frameBox = frame.getBoundingClientRect();
    const svgBox = svg.getBoundingClientRect();
    if (svgBox.width > frame.clientWidth + 0.5) problems.push(`the drawing is ${svgBox.width} px wide in a ${frame.clientWidth} px frame`);
    if (document.documentElement.scrollWidth > innerWidth) problems.push(`the page is ${document.documentElement.scrollWidth} px wide in a ${innerWidth} px window`);
    // A view as wide as the drawing shows all of it: nothing cut at an edge.
    const [vx, vy, vw, vh] = svg.getAttribute("viewBox").split(" ").map(Number);
    const ink = svg.getBBox();
    if (vw >= ink.width && (ink.x < vx - 0.5 || ink.x + ink.width > vx + vw + 0.5)) problems.push(`the drawing (${ink.x}..${ink.x + ink.width}) is cut at the edge of its view (${vx}..${vx + vw})`);
    if (vh >= ink.height && (ink.y < vy - 0.5 || ink.y + ink.height > vy + vh + 0.5)) problems.push(`the drawing (${ink.y}..${ink.y + ink.height}) is cut at the top or bottom of its view (${vy}..${vy + vh})`);
    const asked = svg.querySelector("[data-mark=asked]");
    if (asked) {
      const a = asked.getBoundingClientRect();
      const seen = { left: Math.max(0, frameBox.left), right: Math.min(innerWidth, frameBox.right), top: frameBox.top, bottom: frameBox.bottom };
      if (a.left < seen.left - 0.5 || a.right > seen.right + 0.5 || a.top < seen.top - 0.5 || a.bottom > seen.bottom + 0.5) problems.push("the asked candidate is out of sight");
    }
    return problems;
  });
}

test("the museum from the example picker to the policy", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.selectOption("#example", "museum");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.match(await page.textContent("#question"), /^Do you want the route to pass through .+\?$/);
  assert.match(await page.textContent("#explanation"), /every route to the goal passes/);
  assert.ok((await page.$$("[data-mark=candidate]")).length > 0, "candidates are marked");
  assert.equal((await page.$$("[data-mark=asked]")).length, 1, "the open question is marked");
  const explanations = await page.$$eval("#candidates .why", (items) => items.map((i) => i.textContent));
  assert.ok(explanations.length > 0 && explanations.every((e) => /every route to the goal passes|Every route to the goal passes/.test(e)), explanations.join(" | "));
  // The answers are named for what they do; the key is a shortcut, not part of the name.
  const yes = page.getByRole("button", { name: "Yes, pass through it", exact: true });
  assert.equal(await yes.count(), 1);
  assert.equal(await yes.getAttribute("aria-keyshortcuts"), "y");
  assert.equal(await page.getByRole("button", { name: "No", exact: true }).getAttribute("aria-keyshortcuts"), "n");
  await page.screenshot({ path: join(shots, "museum-question.png"), fullPage: true });
  const asked = await answerAll(page, true);
  assert.ok(asked >= 1);
  assert.match(await page.textContent("#outcome"), /^(From|No route)/);
  assert.match(await page.textContent("#outcome-value"), /^Value \d[\d.]*: the chance of reaching .+, counted 5% less for every step it takes \(1 is best\)\./);
  assert.ok((await page.$$("path[data-policy]")).length > 0, "the policy's edges are drawn");
  // Once finished, the candidates are past ones, each with what became of it.
  assert.match(await page.textContent("#candidates-hint"), /^The session is finished/);
  const session = await api(base, `/v1/sessions/${await sessionId(page)}`);
  const answered = new Set(session.answers.map((a) => a.state));
  const notes = await page.$$eval("#candidates li", (items) => items.map((i) => i.querySelector(".note")?.textContent || ""));
  session.candidates.forEach((c, i) => assert.ok(answered.has(c.state) ? /you said (yes|no)/.test(notes[i]) : /not asked/.test(notes[i]), `${c.label}: ${notes[i]}`));
  assert.match(await page.textContent("#prior-hint"), /share of the ways of seeing the task/);
  await page.screenshot({ path: join(shots, "museum-policy.png"), fullPage: true });
  assert.deepEqual(problems, []);
});

test("the outcome is said in words first, its route in order, and the route drawn whole", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.selectOption("#example", "museum");
  await page.click("#start");
  // No to every question: the robot may take any route it likes.
  await answerAll(page, false, "#no");
  const outcome = await api(base, `/v1/sessions/${await sessionId(page)}/policy`);
  const policy = outcome.kind === "achievable" ? outcome : outcome.best_effort;
  assert.ok(policy.route.length >= 2, JSON.stringify(policy.route));
  const said = await page.textContent("#outcome");
  let at = -1;
  for (const step of policy.route) {
    const next = said.indexOf(step.label, at + 1);
    assert.ok(next > at, `"${step.label}" comes next in: ${said}`);
    at = next;
  }
  assert.match(said, /with probability (1|0\.\d{1,3})( in (about )?[\d.]+ steps?)?\.$/);
  assert.ok(!/value/i.test(said), "the sentence has no jargon");
  // Words first, then the drawing, then the step-through control.
  const order = await page.evaluate(() => ["#outcome", "#drawing", "#policy-steps"].map((s) => document.querySelector(s).getBoundingClientRect().top));
  assert.ok(order[0] < order[1] && order[1] < order[2], order.join(" "));
  // The whole route at once: every state on it and every edge between them.
  for (const step of policy.route) assert.ok(await page.$(`[data-state="${step.state}"] [data-route=state]`), `${step.state} is on the drawn route`);
  for (let i = 1; i < policy.route.length; i++) {
    assert.ok(await page.$(`path[data-route="${policy.route[i - 1].state} ${policy.route[i].state}"]`), `the edge ${policy.route[i - 1].state} -> ${policy.route[i].state} is drawn on the route`);
  }
  // Stepping through the policy's stages moves neither the states nor the view.
  const places = () => page.$$eval("#drawing [data-state] rect", (rects) => [rects[0].ownerSVGElement.getAttribute("viewBox"), ...rects.map((r) => `${r.parentNode.dataset.state} ${r.getAttribute("x")} ${r.getAttribute("y")}`)]);
  const before = await places();
  assert.ok(await page.isVisible("#steps"), "the policy has stages");
  await page.click("#step-next");
  assert.match(await page.textContent("#step-label"), /^Stage 2 of \d+: after passing .+\.$/);
  assert.deepEqual(await places(), before);
  await page.screenshot({ path: join(shots, "museum-route.png"), fullPage: true });
  // On a phone too the outcome opens with the whole route in view.
  const { page: phone, problems: phoneProblems } = await open(base, { width: 390, height: 844 });
  await phone.selectOption("#example", "museum");
  await phone.click("#start");
  await answerAll(phone, false, "#no");
  const route = (await api(base, `/v1/sessions/${await sessionId(phone)}/policy`)).route ?? [];
  const frame = await phone.locator("#drawing svg").boundingBox();
  for (const step of route) {
    const box = await phone.locator(`#drawing [data-state="${step.state}"]:not([data-badge])`).first().boundingBox();
    assert.ok(box && box.x >= frame.x - 1 && box.x + box.width <= frame.x + frame.width + 1, `${step.state} is in view: ${JSON.stringify(box)} in ${JSON.stringify(frame)}`);
  }
  await phone.screenshot({ path: join(shots, "museum-route-390.png"), fullPage: true });
  assert.deepEqual(phoneProblems, []);
  assert.deepEqual(problems, []);
});

test("the grid: a question answered by choosing its cell, the policy arrows on the right cells", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  let native = false;
  page.on("dialog", (dialog) => { native = true; dialog.dismiss(); });
  await page.selectOption("#example", "grid");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  const id = await sessionId(page);
  const query = await api(base, `/v1/sessions/${id}/query`);
  await page.click(`[data-candidate="${query.state}"]`);
  await page.waitForSelector("#choice[open]");
  assert.equal(await page.textContent("#choice-question"), query.question);
  await page.click("#choice-yes");
  await page.waitForFunction((s) => !document.querySelector(`[data-candidate="${s}"]`), query.state);
  const session = await api(base, `/v1/sessions/${id}`);
  assert.deepEqual(session.answers[0], { state: query.state, is_subgoal: true });
  // The badge of an answer is drawn above the doors and the route.
  assert.ok(await page.$(`[data-layer=badges] [data-state="${query.state}"] [data-mark=yes]`), "the yes badge is on top");
  if (session.next_query) {
    // The answers given are counted, in words that agree with their number.
    await page.waitForFunction(() => /\(1 answer so far\)/.test(document.querySelector("#remaining").textContent));
    assert.ok(!/\b1 more questions\b/.test(await page.textContent("#remaining")), await page.textContent("#remaining"));
  }
  await answerAll(page);
  const outcome = await api(base, `/v1/sessions/${id}/policy`);
  // Infeasible outcomes draw their best effort.
  const policy = outcome.kind === "achievable" ? outcome : outcome.best_effort;
  const drawn = await page.$$eval("line[data-policy]", (lines) => lines.map((l) => `${l.dataset.policy} ${l.dataset.action}`));
  assert.ok(drawn.length > 0, "arrows are drawn");
  const rules = new Set(policy.policy.rules.map((r) => `${r.state} ${r.action}`));
  for (const arrow of drawn) assert.ok(rules.has(arrow), `${arrow} is a rule of the policy`);
  const first = policy.policy.rules[0];
  assert.ok(drawn.includes(`${first.state} ${first.action}`), "the first step's rules are drawn");
  assert.ok(await page.$("polyline[data-route]"), "the route is drawn");
  if (outcome.kind === "infeasible") {
    // Labels with commas stay apart in a list.
    assert.match(await page.textContent("#outcome"), /\u201crow \d, column \d\u201d and \u201crow \d, column \d\u201d/);
  }
  // One-way doors are not arrows: grey wedges, apart from the blue policy arrows.
  assert.equal((await page.$$("#drawing polygon[data-door]")).length, 2);
  await page.screenshot({ path: join(shots, "grid-policy.png"), fullPage: true });
  // The drawing as a standalone SVG file, policy arrows included.
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download")]);
  const saved = join(shots, "grid-policy.svg");
  await download.saveAs(saved);
  const svg = readFileSync(saved, "utf8");
  assert.match(svg, /^<svg [^>]*xmlns="http:\/\/www.w3.org\/2000\/svg"/);
  assert.equal((svg.match(/data-policy=/g) || []).length, drawn.length);
  // The file carries the legend the page shows, every entry of it, below the drawing.
  const shown = await page.$$eval("#legend .legend li", (items) => items.map((item) => item.textContent));
  const filed = await page.evaluate((text) => {
    const doc = new DOMParser().parseFromString(text, "image/svg+xml");
    const key = doc.querySelector("[data-legend]");
    return key ? [...key.querySelectorAll("text")].map((t) => [...t.querySelectorAll("tspan")].map((s) => s.textContent).join(" ")) : null;
  }, svg);
  assert.ok(shown.length > 0, "the page shows a legend");
  assert.deepEqual(filed, shown, "the downloaded drawing carries the shown legend");
  // On a door every action moves the door's way, and so does its policy arrow, in every stage.
  const doors = { r0c2: [1, 0], r2c0: [0, 1] };
  let onDoors = 0;
  for (let stage = 0; stage < 20; stage++) {
    const arrows = await page.$$eval("#drawing line[data-policy]", (lines) => lines.map((l) => ({ state: l.dataset.policy, dx: l.x2.baseVal.value - l.x1.baseVal.value, dy: l.y2.baseVal.value - l.y1.baseVal.value })));
    for (const arrow of arrows.filter((a) => doors[a.state])) {
      const [dx, dy] = doors[arrow.state];
      assert.ok(Math.sign(arrow.dx) === dx && Math.sign(arrow.dy) === dy, `the arrow on the door ${arrow.state} points its way`);
      onDoors += 1;
    }
    if (!(await page.isVisible("#steps")) || await page.isDisabled("#step-next")) break;
    await page.click("#step-next");
  }
  assert.ok(onDoors > 0, "a policy arrow on a door was checked");
  assert.equal(native, false, "no native dialog");
  assert.deepEqual(problems, []);
});

test("a candidate chosen on the drawing: Cancel and Escape record nothing, No records no", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  let native = false;
  page.on("dialog", (dialog) => { native = true; dialog.dismiss(); });
  await page.selectOption("#example", "grid");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  const id = await sessionId(page);
  const chosen = await page.getAttribute("[data-candidate]", "data-candidate");
  await page.click(`[data-candidate="${chosen}"]`);
  await page.waitForSelector("#choice[open]");
  // The chosen cell is ringed, and stays in view above the dialog.
  const ringed = await page.$$eval("#drawing [data-chosen]", (nodes) => nodes.map((n) => n.closest("[data-candidate]").getAttribute("data-candidate")));
  assert.deepEqual(ringed, [chosen]);
  const [cell, dialog] = await Promise.all([page.locator(`[data-candidate="${chosen}"]`).boundingBox(), page.locator("#choice").boundingBox()]);
  assert.ok(cell.y + cell.height <= dialog.y || cell.y >= dialog.y + dialog.height, `the cell (${cell.y}) is not under the dialog (${dialog.y})`);
  await page.screenshot({ path: join(shots, "choice.png") });
  // On a phone too: the chosen place above the short sheet of the dialog.
  const { page: phone } = await open(base, { width: 390, height: 844 });
  await phone.goto(`${base}/#/sessions/${id}`);
  await phone.waitForSelector(`[data-candidate="${chosen}"]`);
  await phone.locator(`[data-candidate="${chosen}"]`).scrollIntoViewIfNeeded();
  await phone.click(`[data-candidate="${chosen}"]`);
  await phone.waitForSelector("#choice[open]");
  const [small, sheet] = await Promise.all([phone.locator(`[data-candidate="${chosen}"]`).boundingBox(), phone.locator("#choice").boundingBox()]);
  assert.ok(small.y + small.height <= sheet.y, `the place (${small.y + small.height}) is above the dialog (${sheet.y})`);
  await phone.screenshot({ path: join(shots, "choice-390.png") });
  await phone.keyboard.press("Escape");
  await phone.context().close();
  await page.click("#choice-cancel");
  await page.waitForSelector("#choice:not([open])", { state: "attached" });
  assert.equal(await page.$("#drawing [data-chosen]"), null, "no ring once cancelled");
  await page.click(`[data-candidate="${chosen}"]`);
  await page.waitForSelector("#choice[open]");
  await page.keyboard.press("Escape");
  await page.waitForSelector("#choice:not([open])", { state: "attached" });
  await new Promise((r) => setTimeout(r, 200));
  assert.deepEqual((await api(base, `/v1/sessions/${id}`)).answers, [], "nothing recorded");
  assert.ok(await page.$(`[data-candidate="${chosen}"]`), "still open to an answer");
  await page.click(`[data-candidate="${chosen}"]`);
  await page.waitForSelector("#choice[open]");
  await page.click("#choice-no");
  await page.waitForFunction((s) => !document.querySelector(`[data-candidate="${s}"]`), chosen);
  assert.deepEqual((await api(base, `/v1/sessions/${id}`)).answers, [{ state: chosen, is_subgoal: false }]);
  assert.equal(native, false, "no native dialog");
  assert.deepEqual(problems, []);
});

for (const width of [1440, 360]) {
  test(`drawings a person can read at ${width} px: the museum, the grid, FrozenLake, DRN and PRISM`, async () => {
    const base = await startService();
    for (const model of ["museum", "grid", "frozenlake", "drn", "prism"]) {
      const { page, problems } = await open(base, { width, height: width > 500 ? 900 : 740 });
      await startModel(page, model);
      assert.deepEqual(await drawingProblems(page), [], `${model} at ${width} px, first view`);
      await page.screenshot({ path: join(shots, `${model}-${width}-first.png`), fullPage: true });
      await answerAll(page);
      assert.ok((await page.$$("#drawing [data-route]")).length > 0, `${model}: the route is drawn`);
      assert.deepEqual(await drawingProblems(page), [], `${model} at ${width} px, outcome`);
      await page.screenshot({ path: join(shots, `${model}-${width}-outcome.png`), fullPage: true });
      assert.deepEqual(problems, [], model);
      await page.context().close();
    }
  });
}

for (const width of [1440, 390]) {
  test(`not sure, undo and change on the museum at ${width} px`, async () => {
    const base = await startService();
    const { page, problems } = await open(base, { width, height: 900 });
    await page.selectOption("#example", "museum");
    await page.click("#start");
    await page.waitForSelector("#question-panel:not([hidden])");
    const id = await sessionId(page);
    const first = await page.textContent("#question");
    assert.equal(await page.getByRole("button", { name: "Not sure", exact: true }).getAttribute("aria-keyshortcuts"), "s");
    await page.click("#not-sure");
    await page.waitForSelector("#undo-line:not([hidden])");
    assert.match(await page.textContent("#undo-text"), /^You said not sure about .+\.$/);
    assert.equal((await page.$$("[data-mark=not-sure]")).length, 1, "the answer is marked on the drawing");
    assert.match(await page.textContent("#legend"), /you said not sure/);
    assert.match(await page.textContent("#candidates"), /you said not sure/);
    await page.screenshot({ path: join(shots, `museum-not-sure-${width}.png`), fullPage: true });
    // Undo takes it back: the same question again, nothing answered.
    await page.click("#undo");
    await page.waitForFunction((q) => document.querySelector("#question").textContent === q && document.querySelector("#undo-line").hidden, first);
    assert.deepEqual((await api(base, `/v1/sessions/${id}`)).answers, []);
    // Not sure by its key, then yes to the rest.
    await page.keyboard.press("s");
    await page.waitForFunction((q) => document.querySelector("#question").textContent !== q, first);
    await answerAll(page, false);
    const before = await api(base, `/v1/sessions/${id}`);
    const unsure = before.answers.find((a) => a.not_sure);
    assert.ok(unsure, JSON.stringify(before.answers));
    // Change beside the answered place: yes to it now.
    const label = before.candidates.find((c) => c.state === unsure.state).label;
    await page.getByRole("button", { name: `Change your answer about ${label}` }).click();
    await page.waitForSelector("#choice[open]");
    assert.equal(await page.textContent("#choice-before"), "Before, you said not sure.");
    assert.equal(await page.isVisible("#choice-withdraw"), true);
    await page.screenshot({ path: join(shots, `museum-change-${width}.png`) });
    await page.click("#choice-yes");
    await page.waitForFunction(() => /You changed your answer about .+ to yes\./.test(document.querySelector("#undo-text").textContent));
    const after = await api(base, `/v1/sessions/${id}`);
    assert.deepEqual(after.answers.find((a) => a.state === unsure.state), { state: unsure.state, is_subgoal: true });
    assert.match(await page.textContent("#candidates"), new RegExp(`${label}\\(you said yes`));
    // Take it back from the dialog: unknown again, and the session goes on from there.
    await page.getByRole("button", { name: `Change your answer about ${label}` }).click();
    await page.click("#choice-withdraw");
    await page.waitForFunction(() => /You took back your answer about/.test(document.querySelector("#undo-text").textContent));
    const withdrawn = await api(base, `/v1/sessions/${id}`);
    assert.ok(!withdrawn.answers.some((a) => a.state === unsure.state), JSON.stringify(withdrawn.answers));
    assert.equal(await page.isVisible("#outcome-panel"), withdrawn.status === "finished");
    await page.screenshot({ path: join(shots, `museum-changed-${width}.png`), fullPage: true });
    assert.deepEqual(problems, []);
  });
}

test("a price on questions: the grid asks about row 1, column 0 last, says what a no saves, and goes straight", async () => {
  const base = await startService();
  const { page, problems } = await open(base, { width: 1440, height: 900 });
  await page.selectOption("#example", "grid");
  await page.fill("#question_price", "0.01");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  const id = await sessionId(page);
  assert.equal((await api(base, `/v1/sessions/${id}`)).options.question_price, 0.01);
  // Answer as a person who wants only row 0, column 2, until the question
  // the price pays for.
  for (;;) {
    const query = (await api(base, `/v1/sessions/${id}`)).next_query;
    if (query.state === "r1c0") break;
    const question = await page.textContent("#question");
    await page.click(query.state === "r0c2" ? "#yes" : "#no");
    await page.waitForFunction((q) => document.querySelector("#question").textContent !== q, question);
  }
  assert.match(await page.textContent("#question"), /row 1, column 0/);
  assert.match(await page.textContent("#explanation"), /If you say no, the route can be about \d+\.\d steps shorter on average\.$/);
  await page.screenshot({ path: join(shots, "grid-priced-question.png"), fullPage: true });
  await page.click("#no");
  await page.waitForSelector("#outcome-panel:not([hidden])");
  const outcome = (await api(base, `/v1/sessions/${id}`)).outcome;
  assert.ok(!outcome.subgoals.includes("r1c0"), JSON.stringify(outcome.subgoals));
  await page.screenshot({ path: join(shots, "grid-priced-outcome.png"), fullPage: true });
  assert.deepEqual(problems, []);
});

test("zoom and pan: buttons, Ctrl + wheel and drag move the view, never the page", async () => {
  const base = await startService();
  const { page, problems } = await open(base, { width: 360, height: 740 });
  await startModel(page, "frozenlake");
  // The lake's holes are states no action leaves: said so on the drawing.
  const labels = await page.$$eval("#drawing text", (texts) => texts.map((t) => t.textContent));
  for (const hole of ["5", "7", "11", "12"]) assert.ok(labels.includes(`${hole} (dead end)`), labels.join(" | "));
  assert.ok(!labels.includes("6 (dead end)"));
  assert.match(await page.textContent("#legend"), /\u201c\(dead end\)\u201d after a name: no action leaves that state/);
  const view = () => page.getAttribute("#drawing svg", "viewBox").then((v) => v.split(" ").map(Number));
  const before = await view();
  await page.click("#drawing button[aria-label='Zoom in']");
  const zoomed = await view();
  assert.ok(zoomed[2] < before[2], `zoomed in: ${zoomed} from ${before}`);
  const frame = await page.$("#drawing .viewport");
  await frame.scrollIntoViewIfNeeded();
  const box = await frame.boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 - 60, box.y + box.height / 2, { steps: 5 });
  await page.mouse.up();
  const panned = await view();
  assert.ok(panned[0] > zoomed[0], `dragged left, the view moves right: ${panned} from ${zoomed}`);
  await page.keyboard.down("Control");
  await page.mouse.wheel(0, 200);
  await page.keyboard.up("Control");
  const out = await view();
  assert.ok(out[2] > panned[2], `Ctrl + wheel zooms out: ${out} from ${panned}`);
  await page.click("#drawing button[aria-label='Show the whole model']");
  const whole = await view();
  const width = Number(await page.getAttribute("#drawing svg", "data-width"));
  assert.ok(whole[2] >= width - 0.5, `the whole model shows: ${whole}`);
  assert.ok(await page.evaluate(() => document.documentElement.scrollWidth <= innerWidth));
  assert.deepEqual(problems, []);
});

test("a model of more than 2,500 states is listed, not drawn", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  const many = Array.from({ length: 3000 }, (_, i) => `x${i}`);
  const robot = {
    states: ["s", "m", "n", "g", ...many],
    start: "s",
    goals: ["g"],
    transitions: [
      { from: "s", action: "via m", outcomes: { m: 1 } },
      { from: "s", action: "via n", outcomes: { n: 1 } },
      { from: "s", action: "wander", outcomes: Object.fromEntries(many.map((x) => [x, 1 / many.length])) },
      { from: "m", action: "on", outcomes: { g: 1 } },
      { from: "n", action: "on", outcomes: { g: 1 } },
    ],
  };
  const humans = [
    { transitions: [robot.transitions[0], robot.transitions[3]] },
    { transitions: [robot.transitions[1], robot.transitions[4]] },
  ];
  await page.selectOption("#example", "files");
  await page.setInputFiles("#robot-file", { name: "robot.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(robot)) });
  await page.setInputFiles("#humans-file", { name: "humans.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(humans)) });
  await page.waitForFunction(() => /too many to draw/.test(document.querySelector("#start-drawing").textContent));
  const started = Date.now();
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.ok(Date.now() - started < 10000, "the page does not hang");
  assert.match(await page.textContent("#drawing"), /3,004 states: too many to draw/);
  assert.equal(await page.$("#drawing svg [data-state]"), null, "no graph is drawn");
  assert.equal((await page.$$("#candidates li")).length, 2);
  await answerAll(page, true); // yes, then no
  const route = await page.$$eval("#route-list li", (items) => items.map((i) => i.textContent));
  assert.ok(route.length === 3 && route[0] === "s" && route[2] === "g", route.join(" "));
  assert.match(await page.textContent("#outcome"), /^From s, the route passes [mn] and reaches g with probability 1 in 2 steps\.$/);
  await page.screenshot({ path: join(shots, "large-model.png"), fullPage: true });
  assert.deepEqual(problems, []);
});

test("a bad file gives an error as a sentence with its field; labels stay text", async () => {
  const base = await startService();
  const { page } = await open(base);
  await page.selectOption("#example", "files");
  const robot = { states: ["a", { id: "b", label: "<img src=x onerror=alert(1)>" }, "c"], start: "a", goals: ["c"], transitions: [{ from: "a", action: "go", outcomes: { b: 0.5 } }] };
  await page.setInputFiles("#robot-file", { name: "robot.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(robot)) });
  await page.setInputFiles("#humans-file", { name: "humans.json", mimeType: "application/json", buffer: Buffer.from("[{}]") });
  await page.click("#start");
  await page.waitForSelector("#errors:not([hidden])");
  const errors = await page.$$eval("#error-list li", (items) => items.map((i) => i.textContent));
  assert.ok(errors.some((e) => e.startsWith("/robot/transitions/0/outcomes (in robot.json): ")), errors.join(" | "));
  assert.equal(await page.textContent("#errors-title"), "The request was refused");
  await page.screenshot({ path: join(shots, "bad-file.png"), fullPage: true });
  // On a phone, where Start is far below it, the refusal is brought into view.
  const { page: phone } = await open(base, { width: 390, height: 844 });
  await phone.selectOption("#example", "files");
  await phone.setInputFiles("#robot-file", { name: "robot.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(robot)) });
  await phone.setInputFiles("#humans-file", { name: "humans.json", mimeType: "application/json", buffer: Buffer.from("[{}]") });
  await phone.click("#start");
  await phone.waitForSelector("#errors:not([hidden])");
  await phone.waitForFunction(() => { const b = document.querySelector("#errors").getBoundingClientRect(); return b.top >= 0 && b.top < innerHeight; });
  await phone.context().close();
  // A valid model whose label is markup: shown as those characters.
  let alerted = false;
  page.on("dialog", (dialog) => { alerted = true; dialog.dismiss(); });
  robot.transitions = [{ from: "a", action: "go", outcomes: { b: 1 } }, { from: "b", action: "go", outcomes: { c: 1 } }];
  await page.setInputFiles("#robot-file", { name: "robot.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(robot)) });
  assert.equal(await page.isVisible("#errors"), false, "a new file clears the old refusal");
  await page.setInputFiles("#humans-file", { name: "humans.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify([{ transitions: robot.transitions }])) });
  await page.click("#start");
  await page.waitForSelector("#outcome-panel:not([hidden])");
  // The robot's only route passes the one candidate: nothing to ask, and the page says why.
  assert.match(await page.textContent("#outcome-detail"), /No question was needed: the route passes the one candidate/);
  assert.ok((await page.textContent("#candidates")).includes("<img src=x onerror=alert(1)>"));
  assert.ok((await page.textContent("#outcome")).includes("<img src=x onerror=alert(1)>"));
  assert.equal(await page.$$eval("img", (images) => images.length), 0);
  assert.equal(alerted, false);
});

test("an option typed wrongly is an error at its field, and nothing is sent", async () => {
  const base = await startService();
  const { page } = await open(base);
  const posted = [];
  page.on("request", (request) => { if (request.method() === "POST") posted.push(request.url()); });
  await page.fill("#prior", "often");
  await page.click("#start");
  await page.waitForSelector("#prior-error:not([hidden])");
  assert.match(await page.textContent("#prior-error"), /\u201coften\u201d is neither a probability nor \u201cfrequency\u201d/);
  assert.equal(await page.getAttribute("#prior", "aria-invalid"), "true");
  assert.ok((await page.getAttribute("#prior", "aria-describedby")).split(" ").includes("prior-error"));
  assert.equal(await page.evaluate(() => document.activeElement.id), "prior");
  for (const [field, typed] of [["discount", "1.5"], ["cost", "0"], ["question_price", "-0.1"]]) {
    await page.fill(`#${field}`, typed);
    await page.click("#start");
    await page.waitForSelector(`#${field}-error:not([hidden])`);
  }
  await page.screenshot({ path: join(shots, "option-errors.png"), fullPage: true });
  await new Promise((r) => setTimeout(r, 200));
  assert.deepEqual(posted, [], "nothing was sent");
  assert.equal(await page.isVisible("#session-panel"), false);
  // A correction clears the error; "frequency" is a prior too.
  await page.fill("#prior", "frequency");
  await page.fill("#discount", "0.9");
  await page.fill("#cost", "2");
  await page.fill("#question_price", "");
  assert.equal(await page.isVisible("#prior-error"), false);
  // The service's own refusal of an option is shown at its field as well.
  await page.route("**/v1/sessions", (route) => route.fulfill({
    status: 422,
    contentType: "application/problem+json",
    body: JSON.stringify({ type: "about:blank", title: "Unprocessable Entity", status: 422, detail: "…", errors: [{ pointer: "/options/discount", message: "the discount must be in (0, 1), got 0.9" }] }),
  }));
  await page.click("#start");
  await page.waitForSelector("#discount-error:not([hidden])");
  assert.equal(await page.textContent("#discount-error"), "The discount must be in (0, 1), got 0.9.");
  assert.ok((await page.$$eval("#error-list li", (items) => items.map((i) => i.textContent))).includes("Discount: the discount must be in (0, 1), got 0.9"));
  assert.equal(posted.length, 1);
});

test("a first visit explains itself: the example in words, drawn; every option explained; New session comes back", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.waitForSelector("#start-drawing svg");
  const about = await page.textContent("#example-about");
  assert.match(about, /hotel/);
  assert.match(about, /metro/);
  assert.equal(about.split(/(?<=[.;!?])\s+(?=[A-Z])/).length, 2, `two sentences: ${about}`);
  assert.ok((await page.$$eval("#start-drawing text", (texts) => texts.map((t) => t.textContent))).some((t) => t.startsWith("the river bridge")));
  for (const field of ["achievement", "strategy", "discount", "prior", "cost", "question_price"]) {
    const hint = await page.textContent(`#${field}-hint`);
    assert.ok(hint.trim().length > 20, field);
    assert.ok((await page.getAttribute(`#${field}`, "aria-describedby")).split(" ").includes(`${field}-hint`), field);
  }
  await page.screenshot({ path: join(shots, "start-museum.png"), fullPage: true });
  await page.selectOption("#example", "grid");
  await page.waitForSelector("#start-drawing polygon[data-door]");
  assert.match(await page.textContent("#example-about"), /one-way doors/);
  await page.screenshot({ path: join(shots, "start-grid.png"), fullPage: true });
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  await page.click("#new-session");
  await page.waitForSelector("#start-panel:not([hidden])");
  assert.equal(await page.isVisible("#session-panel"), false);
  assert.match(page.url(), /#\/$/);
  await page.waitForSelector("#start-drawing svg [data-state]");
  assert.deepEqual(problems, []);
});

test("a reload or a shared address finds the same question", async () => {
  const base = await startService();
  const { page } = await open(base);
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  const question = await page.textContent("#question");
  const address = page.url();
  assert.match(address, /#\/sessions\/[A-Za-z0-9_-]+$/);
  await page.reload();
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.equal(page.url(), address);
  assert.equal(await page.textContent("#question"), question);
  assert.ok((await page.$$("[data-mark=candidate]")).length > 0, "the drawing is back");
  await page.screenshot({ path: join(shots, "reloaded.png"), fullPage: true });
  // The shared address in a fresh context (nothing in its storage).
  const { page: other } = await open(base);
  await other.goto(address);
  await other.waitForSelector("#question-panel:not([hidden])");
  assert.equal(await other.textContent("#question"), question);
  assert.ok((await other.$$("[data-mark=candidate]")).length > 0, "drawn from the session's request");
});

test("a finished session reloaded shows its outcome within a second", async () => {
  const base = await startService();
  const examples = await api(base, "/assets/examples.json");
  const created = await api(base, "/v1/sessions", examples.museum);
  const id = created.id;
  for (let i = 0; i < 20; i++) {
    const session = await (await fetch(`${base}/v1/sessions/${id}?wait=25`)).json();
    if (session.status === "finished") break;
    if (session.next_query) await api(base, `/v1/sessions/${id}/answers`, { state: session.next_query.state, is_subgoal: false });
  }
  const { page } = await open(base);
  await page.goto(`${base}/#/sessions/${id}`);
  await page.waitForSelector("#outcome-panel:not([hidden])", { timeout: 3000 });
  for (let i = 0; i < 2; i++) {
    const started = Date.now();
    await page.reload();
    await page.waitForSelector("#outcome-panel:not([hidden])", { timeout: 3000 });
    const took = Date.now() - started;
    assert.ok(took < 1000, `the outcome showed after ${took} ms`);
    assert.equal(await page.isVisible("#start-panel"), false);
  }
});

test("with an API token the page asks for it once", async () => {
  const base = await startService(["--api-token", "s3cret"]);
  const { page } = await open(base);
  await page.click("#start");
  await page.waitForSelector("#token-panel:not([hidden])");
  await page.screenshot({ path: join(shots, "token.png"), fullPage: true });
  await page.fill("#token-input", "s3cret");
  await page.click("#token-form button");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.equal(await page.evaluate(() => sessionStorage.getItem("implicit-goals:token")), "s3cret");
  assert.equal(await page.evaluate(() => localStorage.length), 0, "nothing outlives the tab");
});

test("a 360 px wide screen", async () => {
  const base = await startService();
  const { page } = await open(base, { width: 360, height: 740 });
  await page.waitForSelector("#start-drawing svg");
  assert.ok(await page.evaluate(() => document.documentElement.scrollWidth) <= 360, "the start view fits");
  // The whole task at first, every place of it in view.
  const outside = await page.evaluate(() => {
    const frame = document.querySelector("#start-drawing svg").getBoundingClientRect();
    return [...document.querySelectorAll("#start-drawing [data-state]")].map((g) => [g.getAttribute("data-state"), g.getBoundingClientRect()])
      .filter(([, b]) => b.left < frame.left - 1 || b.right > frame.right + 1).map(([state]) => state);
  });
  assert.deepEqual(outside, [], "every place of the start view is in view");
  await page.selectOption("#example", "files");
  const files = await page.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(files <= 360, `with the file inputs the start view is ${files} px wide`);
  await page.selectOption("#example", "museum");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  const width = await page.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(width <= 360, `the page is ${width} px wide`);
  assert.ok(await page.isVisible("#yes"));
  await page.screenshot({ path: join(shots, "narrow.png"), fullPage: true });
  // On a touch screen the drawing's hint names no wheel.
  const phone = await (await browser.newContext({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true })).newPage();
  await phone.goto(`${base}/`);
  await phone.waitForSelector("#start-drawing svg");
  const hints = await phone.$$eval(".hint", (nodes) => nodes.map((n) => n.textContent).filter((t) => /^Drag to move/.test(t)));
  assert.ok(hints.length > 0 && hints.every((t) => /pinch or use \+ and \u2212 to zoom/.test(t) && !/wheel/.test(t)), hints.join(" | "));
  await phone.context().close();
});

test("keyboard only: tab to the answers and to a candidate on the drawing", async () => {
  const base = await startService();
  const { page } = await open(base);
  await page.selectOption("#example", "grid");
  await page.focus("#start");
  await page.keyboard.press("Enter");
  await page.waitForSelector("#question-panel:not([hidden])");
  async function tabTo(matches) {
    for (let i = 0; i < 80; i++) {
      await page.keyboard.press("Tab");
      if (await page.evaluate(matches)) return;
    }
    throw new Error("not reachable with Tab");
  }
  await tabTo(() => document.activeElement?.id === "yes");
  const question = await page.textContent("#question");
  await page.keyboard.press("Enter");
  await page.waitForFunction((q) => document.querySelector("#question").textContent !== q || !document.querySelector("#outcome-panel").hidden, question);
  if (await page.isVisible("#question-panel")) {
    await tabTo(() => Boolean(document.activeElement?.dataset?.candidate));
    const chosen = await page.evaluate(() => document.activeElement.dataset.candidate);
    // Space opens the choice and leaves it open; Escape closes it, recording nothing.
    await page.keyboard.press(" ");
    await page.waitForSelector("#choice[open]");
    await new Promise((r) => setTimeout(r, 100));
    assert.ok(await page.$("#choice[open]"), "Space leaves the choice open");
    assert.equal(await page.evaluate(() => document.activeElement.id), "choice-cancel");
    await page.keyboard.press("Escape");
    await page.waitForSelector("#choice:not([open])", { state: "attached" });
    const id = (await page.evaluate(() => location.hash)).split("/").pop();
    assert.ok(!(await api(base, `/v1/sessions/${id}`)).answers.some((a) => a.state === chosen));
    await page.focus(`[data-candidate="${chosen}"]`);
    await page.keyboard.press("Enter");
    await page.waitForSelector("#choice[open]");
    await page.keyboard.press("Shift+Tab");
    assert.equal(await page.evaluate(() => document.activeElement.id), "choice-not-sure");
    await page.keyboard.press("Shift+Tab");
    assert.equal(await page.evaluate(() => document.activeElement.id), "choice-no");
    await page.keyboard.press("Enter");
    await page.waitForFunction((s) => !document.querySelector(`[data-candidate="${s}"]`), chosen);
    const session = await api(base, `/v1/sessions/${id}`);
    assert.ok(session.answers.some((a) => a.state === chosen && a.is_subgoal === false));
  }
  await page.screenshot({ path: join(shots, "keyboard.png"), fullPage: true });
});

test("model files dropped on the page start a session, whichever is dropped first", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  const { grid } = await (await fetch(`${base}/assets/examples.json`)).json();
  // The humans' file first: the JSON array is taken as the human models all the same.
  await drop(page, [["humans.json", grid.humans], ["robot.json", grid.robot]]);
  await page.waitForFunction(() => document.querySelector("#drop-zone").textContent.startsWith("Dropped"));
  assert.equal(await page.textContent("#drop-zone"), "Dropped: robot.json as the robot's model, humans.json as the human models.");
  // The inputs hold the dropped files, as if picked.
  assert.deepEqual(await page.$eval("#robot-file", (input) => [...input.files].map((f) => f.name)), ["robot.json"]);
  assert.deepEqual(await page.$eval("#humans-file", (input) => [...input.files].map((f) => f.name)), ["humans.json"]);
  assert.equal(await page.inputValue("#example"), "files");
  await page.waitForSelector("#start-drawing svg [data-door]");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.ok((await page.$$("[data-candidate]")).length > 0, "the dropped grid is drawn");
  assert.deepEqual(problems, []);
});

test("DRN files as Storm writes them, one per human model, and files picked into the wrong inputs start sessions", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.selectOption("#example", "files");
  const drn = (name) => JSON.parse(readFileSync(join(repository, "examples", "drn", name), "utf8"));
  const text = (name, content) => ({ name, mimeType: "text/plain", buffer: Buffer.from(content) });
  await page.setInputFiles("#robot-file", text("robot.drn", drn("robot.json").drn));
  await page.setInputFiles("#humans-file", drn("humans.json").map((h, i) => text(`human-${i + 1}.drn`, h.drn)));
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.match(await page.textContent("#question"), /^Do you want the route to pass through x=\d & y=\d\?$/);

  // The grid's files the wrong way round: the JSON array is still the humans'.
  await page.click("#new-session");
  await page.waitForSelector("#start-panel:not([hidden])");
  await page.selectOption("#example", "files");
  const { grid } = await (await fetch(`${base}/assets/examples.json`)).json();
  const json = (name, value) => ({ name, mimeType: "application/json", buffer: Buffer.from(JSON.stringify(value)) });
  await page.setInputFiles("#humans-file", []);
  await page.setInputFiles("#robot-file", json("humans.json", grid.humans));
  await page.waitForFunction(() => document.querySelector("#start-drawing").textContent.includes("humans.json: a JSON array, the form of the human models"));
  await page.setInputFiles("#humans-file", json("robot.json", grid.robot));
  await page.waitForSelector("#start-drawing svg [data-door]");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.match(await page.textContent("#question"), /row \d, column \d/);

  // Both picked into the human models' input: the one that is not an array is the robot's.
  await page.click("#new-session");
  await page.waitForSelector("#start-panel:not([hidden])");
  await page.selectOption("#example", "files");
  await page.setInputFiles("#robot-file", []);
  await page.setInputFiles("#humans-file", [json("robot.json", grid.robot), json("humans.json", grid.humans)]);
  await page.waitForSelector("#start-drawing svg [data-door]");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.match(await page.textContent("#question"), /row \d, column \d/);

  // One file dropped alone, after two that were taken, is not guessed at.
  await page.click("#new-session");
  await page.waitForSelector("#start-panel:not([hidden])");
  await drop(page, [["robot.json", grid.robot], ["humans.json", grid.humans]]);
  await page.waitForFunction(() => document.querySelector("#drop-zone").textContent.startsWith("Dropped"));
  await drop(page, [["robot.json", grid.robot]]);
  await page.waitForSelector("#errors:not([hidden])");
  assert.equal(await page.textContent("#errors-title"), "The dropped files were not taken");
  assert.ok(!(await page.textContent("#drop-zone")).startsWith("Dropped"), "no claim of an earlier drop beside the refusal");
  assert.deepEqual(await page.$$eval("#error-list li", (items) => items.map((i) => i.textContent)),
    ["Drop the robot's model and the human models together: two files or more, in any order."]);
  assert.deepEqual(problems, []);
});

test("a model Storm wrote (DRN files) is drawn as the graph it was read into, and runs a whole session", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await startModel(page, "drn");
  assert.match(await page.textContent("#question"), /^Do you want the route to pass through x=\d & y=\d\?$/);
  const drawn = await page.$$eval("#drawing text", (texts) => texts.map((t) => t.textContent));
  assert.ok(drawn.includes("x=1 & y=1"), drawn.join(" | "));
  assert.ok((await page.$$("[data-mark=candidate]")).length > 0, "candidates are marked on the graph");
  await page.screenshot({ path: join(shots, "drn-question.png"), fullPage: true });
  await answerAll(page);
  assert.match(await page.textContent("#outcome"), /^(From|No route)/);
  assert.match(await page.textContent("#outcome-value"), /^Value \d/);
  assert.deepEqual(problems, []);
});

test("a new session forgets the previous one: no stale stages, outcome or route", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.selectOption("#example", "museum");
  await page.click("#start");
  await answerAll(page, false, "#no");
  await page.click("#step-next");
  assert.match(await page.textContent("#step-label"), /^Stage 2 of/);
  await page.click("#new-session");
  await page.waitForSelector("#start-panel:not([hidden])");
  await page.selectOption("#example", "grid");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.equal(await page.isVisible("#policy-steps"), false, "no policy while questions are open");
  assert.equal(await page.isVisible("#outcome-panel"), false, "no outcome while questions are open");
  assert.equal(await page.textContent("#step-label"), "");
  assert.equal((await page.$$("#drawing [data-route]")).length, 0, "no route of the museum");
  assert.ok(!(await page.textContent("#session-panel")).includes("main street"), "nothing of the museum");
  assert.deepEqual(problems, []);
});

test("an address with no session says so, with a way back, and nothing else of a session", async () => {
  const base = await startService();
  const { page } = await open(base);
  await page.goto(`${base}/#/sessions/does-not-exist`);
  await page.waitForSelector("#missing-panel:not([hidden])");
  assert.equal(await page.textContent("#missing-text"), "There is no session does-not-exist: it may have expired or been deleted.");
  for (const other of ["#session-panel", "#start-panel", "#errors"]) assert.equal(await page.isVisible(other), false, other);
  await page.screenshot({ path: join(shots, "missing-session.png"), fullPage: true });
  await page.goto(`${base}/#/sessions/bad.id!`);
  await page.waitForFunction(() => /is not a session address/.test(document.querySelector("#missing-text").textContent));
  assert.equal(await page.isVisible("#start-panel"), false);
  await page.click("#missing-new");
  await page.waitForSelector("#start-panel:not([hidden])");
  assert.equal(await page.isVisible("#missing-panel"), false);
});

/** The text of a file the page downloads when `button` is clicked. */
async function downloaded(page, button) {
  const [file] = await Promise.all([page.waitForEvent("download"), page.click(button)]);
  return { name: file.suggestedFilename(), text: readFileSync(await file.path(), "utf8") };
}

/** What would overflow a narrow screen: the page wider than its window, or a picture wider than its box. */
async function overflow(page) {
  return page.evaluate(() => {
    const problems = [];
    if (document.documentElement.scrollWidth > innerWidth) problems.push(`the page is ${document.documentElement.scrollWidth} px wide in a ${innerWidth} px window`);
    for (const svg of document.querySelectorAll(".chart-host svg")) {
      const host = svg.parentElement.getBoundingClientRect();
      const box = svg.getBoundingClientRect();
      if (box.right > host.right + 0.5) problems.push(`${svg.querySelector("title").textContent} is ${box.width} px wide in ${host.width} px`);
      for (const text of svg.querySelectorAll("text")) {
        const r = text.getBoundingClientRect();
        if (r.right > box.right + 0.5 || r.left < box.left - 0.5) problems.push(`"${text.textContent}" is cut at the edge of ${svg.querySelector("title").textContent}`);
      }
    }
    return problems;
  });
}

test("a scenario: made on the page, shared, answered by two people, its answers pictured and downloaded", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.context().grantPermissions(["clipboard-read", "clipboard-write"], { origin: base });
  await page.selectOption("#example", "museum");
  assert.equal(await page.isVisible("#learn"), false, "learning belongs to a scenario");
  await page.check("#audience-many");
  await page.fill("#scenario-name", "The museum, for the class");
  assert.equal(await page.isVisible("#refit-every"), false, "how often to fit belongs to learning");
  await page.check("#learn");
  assert.equal(await page.inputValue("#refit-every"), "10", "the default, said");
  assert.equal((await page.textContent("#start")).trim(), "Create the scenario");
  await page.screenshot({ path: join(shots, "start-scenario.png"), fullPage: true });
  // A wrong number is an error at its field, and nothing is sent.
  await page.fill("#refit-every", "0");
  await page.click("#start");
  await page.waitForSelector("#refit-every-error:not([hidden])");
  assert.match(await page.textContent("#refit-every-error"), /^Give a whole number of finished sessions from 1 to 10000 \(for example 10\); 0 is not one\.$/);
  await page.fill("#refit-every", "3");
  const sent = page.waitForRequest((r) => r.method() === "POST" && new URL(r.url()).pathname === "/v1/scenarios");
  await page.click("#start");
  const posted = JSON.parse((await sent).postData());
  await page.waitForURL(/#\/scenarios\/[A-Za-z0-9_-]+$/);
  const id = await sessionId(page);
  await page.waitForSelector("#share:not([hidden])");
  const scenario = await api(base, `/v1/scenarios/${id}`);
  assert.equal(scenario.name, "The museum, for the class");
  assert.equal(scenario.learn, true);
  assert.equal(posted.refit_every, 3, JSON.stringify(posted));
  assert.equal(await page.textContent("#scenario-title"), "Scenario: The museum, for the class");
  // The address to share is absolute: the participants' page with the join key; the copy button copies it.
  const share = `${base}${scenario.join_path}`;
  assert.match(share, new RegExp(`/#/join/${id}/[A-Za-z0-9_-]{43}$`));
  assert.equal(await page.inputValue("#share-link"), share);
  await page.click("#share-copy");
  await page.waitForFunction(() => document.querySelector("#share-copied").textContent === "Copied.");
  assert.equal(await page.evaluate(() => navigator.clipboard.readText()), share);
  // Its drawing, with the candidates marked; nothing answered yet.
  await page.waitForSelector("#scenario-drawing svg [data-mark=candidate]");
  assert.equal((await page.$$("#scenario-drawing [data-mark=candidate]")).length, scenario.candidates.length);
  assert.equal(await page.getAttribute("#chart-questions svg", "data-sessions"), "0");
  const expected = scenario.expected_cost;
  assert.equal(await page.textContent("#scenario-counts"), `0 sessions started, 0 finished. Expected: ${expected.strategy} questions a session, against ${expected.query_all} questions when asking about every candidate.`);
  assert.equal(await page.$$eval("#prior-table tbody tr", (rows) => rows.length), scenario.candidates.length);
  for (const svg of await page.$$(".chart-host svg")) {
    assert.equal(await svg.getAttribute("role"), "img");
    assert.ok((await svg.$eval("title", (t) => t.textContent)).length > 10);
  }
  await page.screenshot({ path: join(shots, "scenario-empty.png"), fullPage: true });

  // Two people open the shared address: a page each, at its first question.
  const sessions = [];
  for (const [person, button] of [[0, "#p-yes"], [1, "#p-no"]]) {
    const { page: other, problems: theirs } = await open(base);
    await other.goto(share);
    await other.waitForSelector("#p-question:not([hidden])");
    assert.match(await other.textContent("#p-question-text"), /^Do you want the route to pass through .+\?$/);
    const saved = await other.evaluate((key) => JSON.parse(localStorage.getItem(key)), `implicit-goals:joined:${id}`);
    const session = saved.session;
    const body = await api(base, `/v1/sessions/${session}`);
    assert.equal(body.scenario, id);
    if (person === 0) {
      // A reload comes back to the same session, at the same question.
      const question = await other.textContent("#p-question-text");
      await other.reload();
      await other.waitForSelector("#p-question:not([hidden])");
      assert.equal(await other.textContent("#p-question-text"), question);
      await other.screenshot({ path: join(shots, "scenario-session.png"), fullPage: true });
    }
    for (let asked = 0; asked < 20 && await other.isVisible("#p-question"); asked++) {
      const question = await other.textContent("#p-question-text");
      await other.click(button);
      await other.waitForFunction((q) => document.querySelector("#p-question").hidden || document.querySelector("#p-question-text").textContent !== q, question);
    }
    await other.waitForSelector("#p-end:not([hidden])");
    assert.match(await other.textContent("#p-route"), /^(From|The places you said yes to cannot all be passed)/);
    assert.deepEqual(theirs, []);
    sessions.push(session);
    await other.context().close();
  }
  assert.notEqual(sessions[0], sessions[1]);
  assert.equal((await api(base, `/v1/scenarios/${id}`)).stats.sessions, 2, "a reload started no session");

  // The scenario page, still open, follows: two finished sessions pictured.
  await page.waitForSelector('#chart-questions svg[data-sessions="2"]', { timeout: 30000 });
  assert.equal((await page.$$("#chart-questions circle[data-session]")).length, 2);
  assert.match(await page.textContent("#scenario-counts"), /^2 sessions started, 2 finished\./);
  const after = await api(base, `/v1/scenarios/${id}`);
  const outcomes = await page.$eval("#chart-outcomes svg desc", (d) => d.textContent);
  assert.match(outcomes, /^Of 2 finished sessions, /);
  assert.ok(outcomes.includes(`${after.stats.outcomes.achievable} found a route`), outcomes);
  const bars = await page.$eval("#chart-candidates svg desc", (d) => d.textContent);
  for (const c of after.stats.candidates) {
    const label = after.candidates.find((k) => k.state === c.state).label;
    const answered = c.confirmed + c.denied;
    assert.ok(bars.includes(answered ? `${label}: ${c.confirmed} of ${answered} answers yes` : `${label}: no answer yet`), bars);
  }
  assert.deepEqual(await overflow(page), []);
  await page.screenshot({ path: join(shots, "scenario.png"), fullPage: true });

  // The study data: NDJSON with a line a session, CSV with a header and a row a session.
  const ndjson = await downloaded(page, "#download-ndjson");
  assert.match(ndjson.name, /\.ndjson$/);
  const lines = ndjson.text.split("\n").filter((l) => l.trim());
  assert.equal(lines.length, 2);
  assert.deepEqual(new Set(lines.map((l) => JSON.parse(l).id)), new Set(sessions));
  const csv = await downloaded(page, "#download-csv");
  assert.match(csv.name, /\.csv$/);
  const rows = csv.text.split("\n").filter((l) => l.trim());
  assert.equal(rows.length, 3, csv.text);
  assert.match(rows[0], /^id,/);
  assert.ok(sessions.every((s) => rows.slice(1).some((r) => r.startsWith(`${s},`))));

  // The same page at 360 px: nothing wider than the screen.
  const { page: narrow, problems: narrowProblems } = await open(base, { width: 360, height: 740 });
  await narrow.goto(`${base}/#/scenarios/${id}`);
  await narrow.waitForSelector('#chart-questions svg[data-sessions="2"]');
  assert.deepEqual(await overflow(narrow), []);
  await narrow.screenshot({ path: join(shots, "scenario-narrow.png"), fullPage: true });
  await narrow.goto(`${base}/#/`);
  await narrow.check("#audience-many");
  assert.deepEqual(await overflow(narrow), []);
  await narrow.screenshot({ path: join(shots, "start-scenario-narrow.png"), fullPage: true });
  // A person on a phone opens the shared address.
  await narrow.goto(share);
  await narrow.waitForSelector("#p-question:not([hidden])");
  assert.ok(await narrow.evaluate(() => document.documentElement.scrollWidth) <= 360);
  await narrow.screenshot({ path: join(shots, "scenario-session-narrow.png"), fullPage: true });
  // The one in progress comes with the others unless left out.
  await page.uncheck("#download-all");
  const ended = await downloaded(page, "#download-ndjson");
  assert.equal(ended.text.split("\n").filter((l) => l.trim()).length, 2, "the finished ones");
  await page.check("#download-all");
  const everyone = await downloaded(page, "#download-ndjson");
  const statuses = everyone.text.split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l).status).sort();
  assert.deepEqual(statuses, ["awaiting_answer", "finished", "finished"]);
  // Closed on its page: a new person is told so, in plain words.
  await page.click("#share-close");
  await page.waitForSelector("#share-closed:not([hidden])");
  assert.match(await page.textContent("#share-closed"), /^Closed to new participants on /);
  assert.equal(await page.isVisible("#share-close"), false);
  const { page: late } = await open(base, { width: 390, height: 844 });
  await late.goto(share);
  await late.waitForFunction(() => document.querySelector("#p-title").textContent === "This study is closed");
  await late.context().close();
  assert.deepEqual(narrowProblems, []);
  assert.deepEqual(problems, []);
});

test("a study of three conditions: each join given one in turn, the conditions side by side, the comparison in a sentence; a participant never sees theirs", async () => {
  const base = await startService();
  const examples = await api(base, "/assets/examples.json");
  const conditions = [
    { name: "declared" },
    { name: "asks_all", options: { strategy: "query_all" } },
    { name: "sure", options: { priors: { bridge: 0.95 } } },
  ];
  const created = await api(base, "/v1/scenarios", { ...examples.museum, name: "Three ways to ask", conditions });
  const { page, problems } = await open(base);
  await page.goto(`${base}/#/scenarios/${created.id}`);
  await page.waitForSelector("#share:not([hidden])");
  const ready = await api(base, `/v1/scenarios/${created.id}`);
  // A participant from the shared address: one condition, never named on their page.
  const { page: phone, problems: theirs } = await open(base, { width: 390, height: 844 });
  await phone.goto(`${base}${ready.join_path}`);
  await phone.waitForSelector("#p-question:not([hidden])");
  const joined = await phone.evaluate((key) => JSON.parse(localStorage.getItem(key)), `implicit-goals:joined:${created.id}`);
  const their = (await api(base, `/v1/sessions/${joined.session}`)).condition;
  assert.ok(conditions.some((c) => c.name === their), their);
  for (let asked = 0; asked < 20 && await phone.isVisible("#p-question"); asked++) {
    const question = await phone.textContent("#p-question-text");
    await phone.click("#p-yes");
    await phone.waitForFunction((q) => document.querySelector("#p-question").hidden || document.querySelector("#p-question-text").textContent !== q, question);
  }
  await phone.waitForSelector("#p-end:not([hidden])");
  const words = (await phone.evaluate(() => document.body.innerText)).toLowerCase();
  for (const name of ["condition", ...conditions.map((c) => c.name)]) assert.ok(!words.includes(name.toLowerCase()), `the participant's page says ${name}`);
  await phone.screenshot({ path: join(shots, "conditions-participant.png"), fullPage: true });
  assert.deepEqual(theirs, []);
  await phone.context().close();
  // Eleven more, through the API: four blocks of three, every condition four times.
  for (let i = 0; i < 11; i++) {
    let body = await api(base, "/v1/sessions", { scenario: created.id });
    for (let q = 0; q < 20 && body.status === "awaiting_answer"; q++) {
      body = await api(base, `/v1/sessions/${body.id}/answers`, { state: body.next_query.state, is_subgoal: (i + q) % 3 === 0, response_ms: 800 + 150 * i });
    }
  }
  const after = await api(base, `/v1/scenarios/${created.id}`);
  assert.deepEqual(after.stats.conditions.map((c) => c.sessions), [4, 4, 4]);
  await page.waitForFunction(() => document.querySelectorAll("#conditions-table tbody tr").length === 3
    && [...document.querySelectorAll("#conditions-table tbody tr td:nth-child(3)")].every((cell) => cell.textContent === "4"), null, { timeout: 30000 });
  assert.equal(await page.isVisible("#conditions-section"), true);
  const rows = await page.$$eval("#conditions-table tbody tr", (trs) => trs.map((tr) => [...tr.children].map((cell) => cell.textContent)));
  assert.deepEqual(rows.map((r) => r[0]), ["declared", "asks_all", "sure"]);
  // The sentence a researcher pastes, with the figures of the scenario's body.
  const sentences = await page.$$eval("#comparison-sentences li", (items) => items.map((li) => li.textContent));
  assert.equal(sentences.length, 2);
  after.stats.comparison.forEach((entry, i) => {
    const sentence = sentences[i];
    assert.match(sentence, new RegExp(`^${entry.condition} asked (as many questions per person as declared|[0-9.]+ (fewer|more) questions? per person than declared) \\(95% interval -?[0-9.]+ to -?[0-9.]+; 4 and 4 people\\)\\.$`), sentence);
    if (entry.difference !== 0) {
      const said = Number(sentence.match(/asked ([0-9.]+)/)[1]);
      assert.ok(Math.abs(said - Math.abs(entry.difference)) <= 0.05 + 1e-9, `${sentence} for ${entry.difference}`);
      assert.ok(sentence.includes(entry.difference < 0 ? "fewer" : "more"), sentence);
    }
  });
  // The pictures: a mean with its interval a condition, times and outcomes.
  assert.equal((await page.$$("#chart-condition-questions [data-part=mean]")).length, 3);
  assert.equal((await page.$$("#chart-condition-questions [data-part=interval]")).length, after.stats.conditions.filter((c) => c.questions.ci95).length);
  assert.equal((await page.$$("#chart-condition-times [data-part=median]")).length, 3);
  const outcomes = await page.$eval("#chart-condition-outcomes svg desc", (d) => d.textContent);
  for (const c of after.stats.conditions) assert.ok(outcomes.includes(`${c.name}: ${c.outcomes.achievable} achievable, ${c.outcomes.infeasible} infeasible`), outcomes);
  assert.deepEqual(await overflow(page), []);
  await page.screenshot({ path: join(shots, "conditions.png"), fullPage: true });
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  assert.deepEqual(await overflow(page), []);
  await page.screenshot({ path: join(shots, "conditions-390.png"), fullPage: true });
  await page.locator("#conditions-section").screenshot({ path: join(shots, "conditions-section-390.png") });
  assert.deepEqual(problems, []);
});

test("a scenario made with the API is shown and shared; one that is not there says so", async () => {
  const base = await startService();
  const examples = await api(base, "/assets/examples.json");
  const created = await api(base, "/v1/scenarios", { ...examples.grid, learn: false });
  const { page, problems } = await open(base);
  // Seen first while computing (its first read answered so here): its progress in words, then
  // one held read brings it ready; nothing is polled.
  let reads = 0;
  await page.route((url) => url.pathname === `/v1/scenarios/${created.id}`, async (route) => {
    reads += 1;
    if (reads === 1) {
      const computing = { ...created, status: "computing", progress: { phase: "bottlenecks", done: 1, total: 3 } };
      await route.fulfill({ status: 200, contentType: "application/json", headers: { etag: '"computing"' }, body: JSON.stringify(computing) });
      return;
    }
    if (reads === 2) await new Promise((r) => setTimeout(r, 1500));
    await route.continue();
  });
  await page.goto(`${base}/#/scenarios/${created.id}`);
  await page.waitForFunction(() => /^Computing: finding the places .+ \(step 1 of 3\)$/.test(document.querySelector("#scenario-status").textContent));
  assert.equal(await page.isVisible("#share"), false, "no address to share before it is ready");
  await page.screenshot({ path: join(shots, "scenario-computing.png"), fullPage: true });
  await page.waitForSelector("#share:not([hidden])");
  assert.ok(reads <= 3, `${reads} reads`);
  assert.equal(await page.textContent("#scenario-title"), "Scenario");
  assert.match(await page.textContent("#prior-about"), /does not learn/);
  await page.waitForSelector("#scenario-drawing svg [data-door]");
  await page.click("#share-open");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.match(page.url(), /#\/sessions\/[A-Za-z0-9_-]+$/);
  assert.equal((await api(base, `/v1/sessions/${await sessionId(page)}`)).scenario, created.id);
  // A question answered on this page carries the time it took to the study data.
  await page.waitForTimeout(300);
  const question = await page.textContent("#question");
  await page.click("#no");
  await page.waitForFunction((q) => document.querySelector("#question").textContent !== q || !document.querySelector("#outcome-panel").hidden, question);
  const [row] = (await (await fetch(`${base}/v1/scenarios/${created.id}/sessions?status=all`)).text()).split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
  assert.ok(Number.isInteger(row.answers[0].response_ms) && row.answers[0].response_ms >= 300, JSON.stringify(row.answers));
  assert.deepEqual(problems, []);
  await page.goto(`${base}/#/scenarios/not-there/new`);
  await page.waitForSelector("#missing-panel:not([hidden])");
  assert.equal(await page.textContent("#missing-text"), "There is no scenario not-there: it may have expired or been deleted.");
  await page.goto(`${base}/#/scenarios/not-there`);
  await page.waitForFunction(() => /There is no scenario not-there/.test(document.querySelector("#missing-text").textContent) && !document.querySelector("#missing-panel").hidden);
  for (const other of ["#session-panel", "#start-panel", "#scenario-panel"]) assert.equal(await page.isVisible(other), false, other);
  // An expected number of questions, said as a person would.
  const said = await page.evaluate(async () => {
    const { questionsWord } = await import("/assets/words.js");
    return [1, 1.0000001, 0.5, 2.5].map(questionsWord);
  });
  assert.deepEqual(said, ["1 question", "1 question", "0.5 questions", "2.5 questions"]);
});

/** The words a participant's page must never show. */
const JARGON = /\b(policy|policies|candidates?|values?|stages?|discount|priors?|bottlenecks?|models?|sessions?)\b/i;

/** Whether the question and its buttons are on screen without scrolling. */
async function questionInView(page) {
  return page.evaluate(() => {
    const inView = (node) => {
      const box = node.getBoundingClientRect();
      return box.top >= 0 && box.bottom <= innerHeight && box.left >= 0 && box.right <= innerWidth;
    };
    return scrollY === 0 && ["#p-question-text", "#p-yes", "#p-no", "#p-not-sure"].every((s) => inView(document.querySelector(s)));
  });
}

test("a participant from a Prolific link on a phone: plain words, the question in view, back to Prolific; their id and timing in the data", async () => {
  const base = await startService(["--api-token", "s3cret"]);
  const examples = await api(base, "/assets/examples.json");
  const completion = "https://app.prolific.com/submissions/complete?cc=C1AB2";
  const body = { ...examples.museum, name: "Getting to the museum", intro: "How would you walk to the museum? It takes two minutes.",
    consent: "Your answers are kept for this study and published without your Prolific ID.", completion: { url: completion, code: "C1AB2" } };
  const created = await (await fetch(`${base}/v1/scenarios`, { method: "POST", headers: { "content-type": "application/json", authorization: "Bearer s3cret" }, body: JSON.stringify(body) })).json();
  // Prolific appends its parameters after the `#` of a link that has one.
  const link = `${base}${created.join_path}?PROLIFIC_PID=5f1a2b&STUDY_ID=study-1&SESSION_ID=visit-9`;
  const { page, problems } = await open(base, { width: 390, height: 844 });
  await page.goto(link);
  await page.waitForSelector("#p-intro:not([hidden])");
  const words = () => page.evaluate(() => document.body.innerText);
  assert.doesNotMatch(await words(), JARGON, "the intro speaks plain words");
  assert.equal(await page.isVisible("#token-panel"), false, "a participant is never asked for a token");
  assert.equal(await page.isVisible("#new-session"), false);
  assert.match(await words(), /published without your Prolific ID/);
  assert.equal(await page.isDisabled("#p-start"), true, "no start before consent");
  await page.screenshot({ path: join(shots, "participant-intro-390.png") });
  await page.check("#p-agree");
  await page.click("#p-start");
  let asked = 0;
  for (; asked < 20; asked++) {
    await page.waitForSelector("#p-question:not([hidden]), #p-end:not([hidden])");
    if (await page.isVisible("#p-end")) break;
    assert.ok(await questionInView(page), "the question and its buttons are on screen without scrolling");
    assert.doesNotMatch(await words(), JARGON, await words());
    assert.match(await page.textContent("#p-progress"), /^Question \d+(, about \d+ more to go|, probably the last)$/);
    if (asked === 0) await page.screenshot({ path: join(shots, "participant-question-390.png") });
    const question = await page.textContent("#p-question-text");
    await page.waitForTimeout(150);
    await page.click(asked % 2 ? "#p-yes" : "#p-no");
    await page.waitForFunction((q) => document.querySelector("#p-question").hidden || document.querySelector("#p-question-text").textContent !== q, question);
  }
  await page.waitForSelector("#p-end:not([hidden])");
  assert.equal(await page.textContent("#p-end-title"), "Thank you");
  assert.equal(await page.textContent("#p-code"), "C1AB2");
  assert.equal(await page.getAttribute("#p-done", "href"), completion);
  assert.match(await page.textContent("#p-route"), /^(From|The places you said yes to cannot all be passed)/);
  assert.doesNotMatch(await words(), JARGON, await words());
  assert.ok(await page.evaluate(() => document.documentElement.scrollWidth) <= 390);
  await page.screenshot({ path: join(shots, "participant-end-390.png") });
  // The study data has the participant's id, the platform's parameters and each answer's timing.
  const rows = await (await fetch(`${base}/v1/scenarios/${created.id}/sessions`, { headers: { authorization: "Bearer s3cret" } })).text();
  const [row] = rows.split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
  assert.equal(row.participant, "5f1a2b");
  assert.deepEqual(row.attributes, { STUDY_ID: "study-1", SESSION_ID: "visit-9" });
  assert.equal(row.answers.length, asked);
  assert.ok(row.answers.every((a) => Number.isInteger(a.response_ms) && a.response_ms >= 100 && a.asked_at), JSON.stringify(row.answers));
  assert.ok(row.consented_at, "the consent is recorded");
  // The same link on another device (the id before the `#` this time) comes back to the same session.
  const { page: again, problems: againProblems } = await open(base, { width: 390, height: 844 });
  await again.goto(`${base}/?PROLIFIC_PID=5f1a2b${created.join_path.slice(1)}`);
  await again.waitForSelector("#p-intro:not([hidden])");
  await again.check("#p-agree");
  await again.click("#p-start");
  await again.waitForSelector("#p-end:not([hidden])");
  assert.equal(await again.textContent("#p-code"), "C1AB2");
  const listed = await (await fetch(`${base}/v1/scenarios/${created.id}/sessions?status=all`, { headers: { authorization: "Bearer s3cret" } })).text();
  assert.equal(listed.split("\n").filter((l) => l.trim()).length, 1, "one participant, one session");
  // A link cut short says so in plain words.
  await again.goto(`${base}/#/join/${created.id}`);
  await again.waitForFunction(() => /This link does not work/.test(document.querySelector("#p-title").textContent));
  assert.doesNotMatch(await again.evaluate(() => document.body.innerText), JARGON);
  assert.deepEqual(againProblems, []);
  assert.deepEqual(problems, []);
});

test("a participant on a phone says not sure, undoes it, and changes an answer at the end", async () => {
  const base = await startService();
  const examples = await api(base, "/assets/examples.json");
  const created = await api(base, "/v1/scenarios", { ...examples.museum, name: "Which way?", intro: "Two minutes about a walk to the museum." });
  const { page, problems } = await open(base, { width: 390, height: 844 });
  await page.goto(`${base}${created.join_path}?PROLIFIC_PID=ponderer`);
  await page.click("#p-start");
  await page.waitForSelector("#p-question:not([hidden])");
  const words = () => page.evaluate(() => document.body.innerText);
  assert.ok(await questionInView(page), "Not sure is on screen with the question");
  assert.equal(await page.isVisible("#p-undo-line"), false, "nothing to undo yet");
  const first = await page.textContent("#p-question-text");
  await page.waitForTimeout(600);
  await page.click("#p-not-sure");
  await page.waitForFunction((q) => document.querySelector("#p-question").hidden || document.querySelector("#p-question-text").textContent !== q, first);
  await page.waitForSelector("#p-undo-line:not([hidden])");
  assert.doesNotMatch(await words(), JARGON, await words());
  await page.screenshot({ path: join(shots, "participant-not-sure-390.png") });
  await page.waitForTimeout(600);
  await page.click("#p-undo");
  await page.waitForFunction((q) => document.querySelector("#p-question-text").textContent === q, first);
  assert.equal(await page.isVisible("#p-undo-line"), false);
  for (let asked = 0; asked < 10; asked++) {
    await page.waitForSelector("#p-question:not([hidden]), #p-end:not([hidden])");
    if (await page.isVisible("#p-end")) break;
    const shown = await page.textContent("#p-question-text");
    await page.waitForTimeout(600);
    await page.click(asked === 0 ? "#p-not-sure" : "#p-no");
    await page.waitForFunction((q) => document.querySelector("#p-question").hidden || document.querySelector("#p-question-text").textContent !== q, shown);
  }
  await page.waitForSelector("#p-end:not([hidden])");
  assert.match(await page.textContent("#p-answers"), /: not sure Change/);
  assert.equal(await page.isVisible("#p-end-undo"), true);
  assert.doesNotMatch(await words(), JARGON, await words());
  await page.screenshot({ path: join(shots, "participant-answers-390.png"), fullPage: true });
  // Change the answer that was not sure: the question again, then the end.
  await page.locator("#p-answers button").first().click();
  await page.waitForSelector("#p-question:not([hidden])");
  assert.equal(await page.textContent("#p-progress"), "Change your answer (you said not sure)");
  assert.equal(await page.textContent("#p-question-text"), first);
  // Keep my answer goes back with nothing changed; Change again, then Yes.
  await page.click("#p-keep");
  await page.waitForSelector("#p-end:not([hidden])");
  await page.locator("#p-answers button").first().click();
  await page.waitForSelector("#p-question:not([hidden])");
  await page.waitForTimeout(600);
  await page.click("#p-yes");
  await page.waitForFunction(() => !/^Change your answer/.test(document.querySelector("#p-progress").textContent) || !document.querySelector("#p-end").hidden);
  const rows = (await (await fetch(`${base}/v1/scenarios/${created.id}/sessions?status=all`)).text()).split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
  const history = rows[0].answers;
  assert.equal(history.filter((a) => a.replaced_at).length, 2, JSON.stringify(history));
  assert.ok(history.some((a) => a.not_sure && a.replaced_at), "the not-sure answer is kept with its replacement time");
  assert.deepEqual(problems, []);
});

test("a participant's double tap answers one question, and a closed study says so to a returning platform link", async () => {
  const base = await startService(["--api-token", "s3cret"]);
  const examples = await api(base, "/assets/examples.json");
  const operator = { "content-type": "application/json", authorization: "Bearer s3cret" };
  const body = { ...examples.museum, name: "Which way?", consent: "I agree to take part." };
  const created = await (await fetch(`${base}/v1/scenarios`, { method: "POST", headers: operator, body: JSON.stringify(body) })).json();
  const { page, problems } = await open(base, { width: 390, height: 844 });
  await page.goto(`${base}${created.join_path}?PROLIFIC_PID=tapper`);
  await page.check("#p-agree");
  await page.click("#p-start");
  await page.waitForSelector("#p-question:not([hidden])");
  const box = await page.locator("#p-yes").boundingBox();
  const question = await page.textContent("#p-question-text");
  await page.waitForTimeout(600);
  // Two taps 150 ms apart where Yes is, as a hurried thumb gives them.
  await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
  await page.waitForTimeout(150);
  await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
  await page.waitForTimeout(1000);
  const rows = (await (await fetch(`${base}/v1/scenarios/${created.id}/sessions?status=all`, { headers: operator })).text()).split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
  assert.equal(rows[0].answers.length, 1, `${question}: ${JSON.stringify(rows[0].answers)}`);
  // Yes to every place: they cannot all be had, and the end says which one is left out.
  for (let asked = 0; asked < 10 && !(await page.isVisible("#p-end")); asked++) {
    await page.waitForSelector("#p-question:not([hidden]), #p-end:not([hidden])");
    if (await page.isVisible("#p-end")) break;
    const shown = await page.textContent("#p-question-text");
    await page.click("#p-yes");
    await page.waitForFunction((q) => document.querySelector("#p-question").hidden || document.querySelector("#p-question-text").textContent !== q, shown);
  }
  await page.waitForSelector("#p-end:not([hidden])");
  assert.match(await page.textContent("#p-route"), /cannot all be passed on one route, so the route keeps as many of them as it can\. It leaves out the (river bridge|city centre)\. From /);
  // Closed: a new participant from the platform is told so, in the study's words.
  await fetch(`${base}/v1/scenarios/${created.id}/close`, { method: "POST", headers: operator });
  const { page: late, problems: lateProblems } = await open(base, { width: 390, height: 844 });
  await late.goto(`${base}${created.join_path}?PROLIFIC_PID=late-comer`);
  await late.waitForFunction(() => /This study is closed/.test(document.querySelector("#p-title").textContent));
  assert.deepEqual(problems, []);
  assert.deepEqual(lateProblems.filter((p) => !/409/.test(p)), []);
});

test("a participant's answer lost to the network is sent again by Try again", async () => {
  const base = await startService(["--api-token", "s3cret"]);
  const examples = await api(base, "/assets/examples.json");
  const operator = { "content-type": "application/json", authorization: "Bearer s3cret" };
  const created = await (await fetch(`${base}/v1/scenarios`, { method: "POST", headers: operator, body: JSON.stringify({ ...examples.museum, name: "Which way?" }) })).json();
  const { page, problems } = await open(base, { width: 390, height: 844 });
  await page.goto(`${base}${created.join_path}`);
  await page.waitForSelector("#p-question:not([hidden])");
  const first = await page.textContent("#p-question-text");
  await page.context().setOffline(true);
  await page.click("#p-no");
  await page.waitForSelector("#p-retry:not([hidden])");
  assert.equal(await page.textContent("#p-title"), "Something went wrong");
  await page.context().setOffline(false);
  await page.click("#p-retry");
  await page.waitForFunction((q) => !document.querySelector("#p-end").hidden || (!document.querySelector("#p-question").hidden && document.querySelector("#p-question-text").textContent !== q), first);
  assert.equal(await page.textContent("#p-title"), "Which way?", "the study's name again");
  const rows = (await (await fetch(`${base}/v1/scenarios/${created.id}/sessions?status=all`, { headers: operator })).text()).split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
  assert.deepEqual(rows[0].answers.map((a) => a.is_subgoal), [false], "the answer tapped offline, sent once");
  assert.deepEqual(problems.filter((p) => !/ERR_INTERNET_DISCONNECTED|Failed to fetch/.test(p)), []);
});

for (const example of ["museum", "grid"]) {
  test(`a participant shown the ${example} on a phone: the whole drawing in the screen's width, the asked place marked, the route drawn at the end`, async () => {
    const base = await startService(["--api-token", "s3cret"]);
    const examples = await api(base, "/assets/examples.json");
    const body = { ...examples[example], name: "Which way?", show_drawing: true };
    const created = await (await fetch(`${base}/v1/scenarios`, { method: "POST", headers: { "content-type": "application/json", authorization: "Bearer s3cret" }, body: JSON.stringify(body) })).json();
    const { page, problems } = await open(base, { width: 390, height: 844 });
    await page.goto(`${base}${created.join_path}`);
    const words = () => page.evaluate(() => `${document.body.innerText}\n${document.querySelector("#p-drawing").textContent}`);
    const fits = () => page.evaluate(() => {
      const box = document.querySelector("#p-map svg").getBoundingClientRect();
      return box.width > 100 && box.left >= 0 && box.right <= innerWidth && document.documentElement.scrollWidth <= innerWidth;
    });
    for (let asked = 0; asked < 30; asked++) {
      await page.waitForSelector("#p-question:not([hidden]), #p-end:not([hidden])");
      if (await page.isVisible("#p-end")) break;
      await page.waitForSelector("#p-drawing:not([hidden])");
      // As a person sees it once the question has settled: its buttons take answers.
      await page.waitForSelector("#p-yes:not([disabled])");
      assert.ok(await questionInView(page), "the question and its buttons come before the drawing");
      assert.ok(await fits(), "the whole drawing fits the width");
      const marked = await page.evaluate(() => document.querySelector("#p-map [data-mark=asked]")?.closest("[data-state]")?.getAttribute("data-state"));
      const [row] = (await (await fetch(`${base}/v1/scenarios/${created.id}/sessions?status=all`, { headers: { authorization: "Bearer s3cret" } })).text()).split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
      const session = await (await fetch(`${base}/v1/sessions/${row.id}`, { headers: { authorization: "Bearer s3cret" } })).json();
      assert.equal(marked, session.next_query.state, "the place asked about is marked");
      assert.doesNotMatch(await words(), JARGON, await words());
      if (asked === 0) await page.screenshot({ path: join(shots, `participant-drawing-${example}-390.png`), fullPage: true });
      const question = await page.textContent("#p-question-text");
      await page.click("#p-no");
      await page.waitForFunction((q) => document.querySelector("#p-question").hidden || document.querySelector("#p-question-text").textContent !== q, question);
    }
    await page.waitForSelector("#p-end:not([hidden])");
    await page.waitForSelector("#p-drawing:not([hidden])");
    assert.ok(await fits(), "the whole route fits the width");
    assert.ok(await page.evaluate(() => document.querySelectorAll("#p-map [data-route]").length > 0), "the route is drawn");
    if (example === "grid") assert.match(await page.textContent("#p-route"), /^From the start at “row 0, column 0”, the route passes .+ and reaches the goal at “row 4, column 4”[ .]/);
    assert.doesNotMatch(await words(), JARGON, await words());
    await page.screenshot({ path: join(shots, `participant-drawing-${example}-end-390.png`), fullPage: true });
    // Without show_drawing the page draws nothing and asks for no model.
    const plain = await (await fetch(`${base}/v1/scenarios`, { method: "POST", headers: { "content-type": "application/json", authorization: "Bearer s3cret" }, body: JSON.stringify({ ...examples[example], name: "Which way?" }) })).json();
    await page.goto(`${base}${plain.join_path}`);
    await page.waitForSelector("#p-question:not([hidden])");
    assert.equal(await page.isVisible("#p-drawing"), false);
    assert.deepEqual(problems, []);
  });
}

test("a scenario behind an API token: the page asks for it, then shows the scenario", async () => {
  const base = await startService(["--api-token", "s3cret"]);
  const examples = await api(base, "/assets/examples.json");
  const response = await fetch(`${base}/v1/scenarios`, { method: "POST", headers: { "content-type": "application/json", authorization: "Bearer s3cret" }, body: JSON.stringify(examples.museum) });
  const created = await response.json();
  const { page } = await open(base);
  await page.goto(`${base}/#/scenarios/${created.id}`);
  await page.waitForSelector("#token-panel:not([hidden])");
  await page.fill("#token-input", "s3cret");
  await page.click("#token-form button");
  await page.waitForSelector("#share:not([hidden])");
  await page.waitForSelector('#chart-questions svg[data-sessions="0"]');
  await page.click("#share-open");
  await page.waitForSelector("#question-panel:not([hidden])");
});
