// The web page (docs/api.md, The web page) end to end in Debian's chromium, headless,
// against the real binary: `node tests/browser/run.mjs target/debug/implicit-goals`.
// Each test saves a screenshot under target/browser/.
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
async function answerAll(page, byKey = false) {
  for (let asked = 0; asked < 20; asked++) {
    await page.waitForSelector("#question-panel:not([hidden]), #outcome-panel:not([hidden])");
    if (await page.isVisible("#outcome-panel")) return asked;
    const question = await page.textContent("#question");
    if (byKey && asked % 2 === 1) await page.keyboard.press("n");
    else await page.click("#yes");
    await page.waitForFunction((q) => document.querySelector("#question").textContent !== q || !document.querySelector("#outcome-panel").hidden, question);
  }
  throw new Error("too many questions");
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
  await page.screenshot({ path: join(shots, "museum-question.png"), fullPage: true });
  const asked = await answerAll(page, true);
  assert.ok(asked >= 1);
  assert.match(await page.textContent("#outcome"), /value \d/);
  assert.ok((await page.$$("path[data-policy]")).length > 0, "the policy's edges are drawn");
  await page.screenshot({ path: join(shots, "museum-policy.png"), fullPage: true });
  assert.deepEqual(problems, []);
});

test("the grid: a question answered by clicking its cell, the policy arrows on the right cells", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.selectOption("#example", "grid");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  const id = (await page.evaluate(() => location.hash)).split("/").pop();
  const query = await (await fetch(`${base}/v1/sessions/${id}/query`)).json();
  page.once("dialog", (dialog) => dialog.accept());
  await page.click(`[data-candidate="${query.state}"]`);
  await page.waitForFunction((s) => !document.querySelector(`[data-candidate="${s}"]`), query.state);
  const session = await (await fetch(`${base}/v1/sessions/${id}`)).json();
  assert.deepEqual(session.answers[0], { state: query.state, is_subgoal: true });
  await answerAll(page);
  const outcome = await (await fetch(`${base}/v1/sessions/${id}/policy`)).json();
  // Infeasible outcomes draw their best effort.
  const policy = outcome.kind === "achievable" ? outcome : outcome.best_effort;
  const drawn = await page.$$eval("line[data-policy]", (lines) => lines.map((l) => `${l.dataset.policy} ${l.dataset.action}`));
  assert.ok(drawn.length > 0, "arrows are drawn");
  const rules = new Set(policy.policy.rules.map((r) => `${r.state} ${r.action}`));
  for (const arrow of drawn) assert.ok(rules.has(arrow), `${arrow} is a rule of the policy`);
  const first = policy.policy.rules[0];
  assert.ok(drawn.includes(`${first.state} ${first.action}`), "the first step's rules are drawn");
  await page.screenshot({ path: join(shots, "grid-policy.png"), fullPage: true });
  // The drawing as a standalone SVG file, policy arrows included.
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download")]);
  const saved = join(shots, "grid-policy.svg");
  await download.saveAs(saved);
  const svg = readFileSync(saved, "utf8");
  assert.match(svg, /^<svg [^>]*xmlns="http:\/\/www.w3.org\/2000\/svg"/);
  assert.equal((svg.match(/data-policy=/g) || []).length, drawn.length);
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
  assert.ok(errors.some((e) => e.startsWith("/robot/transitions/0/outcomes: ")), errors.join(" | "));
  await page.screenshot({ path: join(shots, "bad-file.png"), fullPage: true });
  // A valid model whose label is markup: shown as those characters.
  let alerted = false;
  page.on("dialog", (dialog) => { alerted = true; dialog.dismiss(); });
  robot.transitions = [{ from: "a", action: "go", outcomes: { b: 1 } }, { from: "b", action: "go", outcomes: { c: 1 } }];
  await page.setInputFiles("#robot-file", { name: "robot.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(robot)) });
  await page.setInputFiles("#humans-file", { name: "humans.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify([{ transitions: robot.transitions }])) });
  await page.click("#start");
  await page.waitForSelector("#outcome-panel:not([hidden])");
  assert.ok((await page.textContent("#candidates")).includes("<img src=x onerror=alert(1)>"));
  assert.equal(await page.$$eval("img", (images) => images.length), 0);
  assert.equal(alerted, false);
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
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  const width = await page.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(width <= 360, `the page is ${width} px wide`);
  assert.ok(await page.isVisible("#yes"));
  await page.screenshot({ path: join(shots, "narrow.png"), fullPage: true });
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
    page.once("dialog", (dialog) => dialog.dismiss());
    await page.keyboard.press("Enter");
    await page.waitForFunction((s) => !document.querySelector(`[data-candidate="${s}"]`), chosen);
    const id = (await page.evaluate(() => location.hash)).split("/").pop();
    const session = await (await fetch(`${base}/v1/sessions/${id}`)).json();
    assert.ok(session.answers.some((a) => a.state === chosen && a.is_subgoal === false));
  }
  await page.screenshot({ path: join(shots, "keyboard.png"), fullPage: true });
});

test("model files dropped on the page start a session", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  const { grid } = await (await fetch(`${base}/assets/examples.json`)).json();
  const files = await page.evaluateHandle(([robot, humans]) => {
    const transfer = new DataTransfer();
    transfer.items.add(new File([robot], "robot.json", { type: "application/json" }));
    transfer.items.add(new File([humans], "humans.json", { type: "application/json" }));
    return transfer;
  }, [JSON.stringify(grid.robot), JSON.stringify(grid.humans)]);
  await page.dispatchEvent("body", "drop", { dataTransfer: files });
  await page.waitForFunction(() => document.querySelector("#drop-zone").textContent.startsWith("Dropped"));
  assert.equal(await page.inputValue("#example"), "files");
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.ok((await page.$$("[data-candidate]")).length > 0, "the dropped grid is drawn");
  assert.deepEqual(problems, []);
});

test("a model Storm wrote (DRN files) is drawn as the graph it was read into, and runs a whole session", async () => {
  const base = await startService();
  const { page, problems } = await open(base);
  await page.selectOption("#example", "files");
  for (const [input, name] of [["#robot-file", "robot.json"], ["#humans-file", "humans.json"]]) {
    const buffer = readFileSync(join(repository, "examples", "drn", name));
    await page.setInputFiles(input, { name, mimeType: "application/json", buffer });
  }
  await page.click("#start");
  await page.waitForSelector("#question-panel:not([hidden])");
  assert.match(await page.textContent("#question"), /^Do you want the route to pass through x=\d & y=\d\?$/);
  const drawn = await page.$$eval("#drawing text", (texts) => texts.map((t) => t.textContent));
  assert.ok(drawn.includes("x=1 & y=1"), drawn.join(" | "));
  assert.ok((await page.$$("[data-mark=candidate]")).length > 0, "candidates are marked on the graph");
  await page.screenshot({ path: join(shots, "drn-question.png"), fullPage: true });
  await answerAll(page);
  assert.match(await page.textContent("#outcome"), /value \d/);
  assert.deepEqual(problems, []);
});
