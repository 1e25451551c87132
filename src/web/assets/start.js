// The start view: which models (an example, or files picked or dropped),
// the options as typed with an error at each wrong field, for one person
// or for many (a scenario), and the robot's model drawn.

import { createScenario, createSession, examples } from "./api.js";
import { $, show } from "./dom.js";
import { arrange, readModelFile } from "./files.js";
import { clearErrors, clearFieldErrors, guarded, setFieldError } from "./form_errors.js";
import { SCENARIO_MODEL_KEY } from "./scenario.js";
import { showDrawing } from "./session_view.js";
import { MODEL_KEY, page, store } from "./state.js";
import { listOf } from "./words.js";

/** What each bundled example is, in two sentences. */
const ABOUT = {
  museum: "A tourist goes from their hotel to the museum, and in their picture of the city every way there crosses the river bridge or the city centre, so they would never say that they want to see either. The robot also knows a metro that skips both, so before taking it, it asks whether the route should pass them.",
  grid: "A 5 by 5 grid with a block of walls in the middle, two one-way doors (the grey wedges) and moves that slip sideways one time in ten; the robot may go round either side to the goal. Each of the two human models believes in one route only, along the top and the right or along the left and the bottom, so every cell on it seems unavoidable, and the robot asks which of those cells you want to pass.",
  files: "Your own models: the robot's model and the human models (a JSON array of them, or one file each), in any form the service reads: tabular or grid JSON, DRN files as Storm writes them, or the JSON forms for gymnasium and PRISM that docs/api.md describes. A tabular or grid robot model is drawn here once chosen; models in other tools' forms are drawn when the session starts.",
};

/** The models in the two file inputs, each where it belongs (see `arrange`). */
async function chosenFiles() {
  const robotFile = $("robot-file").files[0];
  const read = await Promise.all([...(robotFile ? [robotFile] : []), ...$("humans-file").files].map(readModelFile));
  // Without a robot file, the robot's model is the one file that is not a
  // JSON array, when there is exactly one; otherwise there is no telling.
  const single = read.length > 1 && read.filter((f) => !Array.isArray(f.model)).length === 1;
  return robotFile || single ? { ...arrange(read), read } : { robot: null, humans: [], read };
}

/** A number typed in a field, or an error sentence. */
function numberIn(field, words) {
  const typed = $(field).value.trim();
  if (typed === "") return { error: `Give ${words}.` };
  if (/^-?\d+,\d+$/.test(typed)) return { error: `\u201c${typed}\u201d is not a number here: write it with a point (${typed.replace(",", ".")}).` };
  const value = Number(typed);
  if (!Number.isFinite(value)) return { error: `\u201c${typed}\u201d is not a number: give ${words}.` };
  return { value, typed };
}

/** The options as typed, or the error sentence of each wrong field. */
export function readOptions() {
  const errors = {};
  const options = { achievement: $("achievement").value, strategy: $("strategy").value };
  const discount = numberIn("discount", "a number between 0 and 1, both excluded (for example 0.95)");
  if (discount.error) errors.discount = discount.error;
  else if (!(discount.value > 0 && discount.value < 1)) errors.discount = `The discount must be between 0 and 1, both excluded (for example 0.95); ${discount.typed} is not.`;
  else options.discount = discount.value;
  const prior = $("prior").value.trim();
  if (prior.toLowerCase() === "frequency") {
    options.prior = "frequency";
  } else {
    const said = numberIn("prior", "a probability between 0 and 1, both excluded (for example 0.5), or the word \u201cfrequency\u201d");
    if (said.error) errors.prior = said.error.replace("is not a number: give", "is neither a probability nor \u201cfrequency\u201d: give");
    else if (!(said.value > 0 && said.value < 1)) errors.prior = `A prior must be a probability between 0 and 1, both excluded (for example 0.5), or the word \u201cfrequency\u201d; ${said.typed} is not.`;
    else options.prior = said.value;
  }
  const cost = numberIn("cost", "a number above 0 (for example 1)");
  if (cost.error) errors.cost = cost.error;
  else if (!(cost.value > 0)) errors.cost = `The cost of a question must be above 0 (for example 1); ${cost.typed} is not.`;
  else options.cost = cost.value;
  if ($("question_price").value.trim() !== "") {
    const price = numberIn("question_price", "a number from 0 (for example 0.01), or nothing");
    if (price.error) errors.question_price = price.error;
    else if (!(price.value >= 0)) errors.question_price = `The price of a question is a number from 0 (for example 0.01), or nothing; ${price.typed} is not.`;
    else options.question_price = price.value;
  }
  return { options, errors };
}

async function models() {
  const example = $("example").value;
  if (example === "files") {
    const { robot, humans, read } = await chosenFiles();
    if (!read.length) throw new Error("Choose the robot's model and the human models, or drop their files on the page.");
    if (!robot) throw new Error($("robot-file").files[0] ? "Every file chosen holds a JSON array, the form of the human models: choose the robot's model too." : "Choose the robot's model too.");
    if (!humans.length) throw new Error(`${robot.name} is the robot's model: choose the human models too.`);
    page.fileNames.robot = robot.name;
    page.fileNames.humans = humans.map((h) => h.name);
    return [robot.model, humans.map((h) => h.model)];
  }
  page.exampleModels ||= await examples();
  const { robot, humans } = page.exampleModels[example];
  return [robot, humans];
}

/** The scenario's `refit_every` as typed, or its error sentence. */
function readRefit() {
  const typed = $("refit-every").value.trim();
  const value = Number(typed);
  return /^\d+$/.test(typed) && value >= 1 && value <= 10000
    ? { value }
    : { error: `Give a whole number of finished sessions from 1 to 10000 (for example 10)${typed ? `; ${typed} is not one` : ""}.` };
}

export async function start(event) {
  event.preventDefault();
  clearFieldErrors();
  const { options, errors } = readOptions();
  const refit = forMany() && $("learn").checked ? readRefit() : null;
  if (refit?.error) errors["refit-every"] = refit.error;
  const wrong = Object.keys(errors);
  if (wrong.length) {
    // Nothing is sent while an option is wrong.
    for (const field of wrong) setFieldError(field, errors[field]);
    clearErrors();
    $(wrong[0]).focus();
    return;
  }
  await guarded(async () => {
    const [robot, humans] = await models();
    const request = { robot, humans, options };
    if (forMany()) {
      const name = $("scenario-name").value.trim();
      const learning = refit ? { learn: true, refit_every: refit.value } : { learn: false };
      const body = await createScenario({ ...request, ...learning, ...(name ? { name } : {}) });
      store(SCENARIO_MODEL_KEY(body.id), JSON.stringify(request));
      location.hash = `#/scenarios/${body.id}`;
      return;
    }
    const body = await createSession(request);
    store(MODEL_KEY(body.id), JSON.stringify(request));
    location.hash = `#/sessions/${body.id}`;
  });
}

/** Puts dropped files into the two inputs, where their forms say (see `arrange`), so the page shows and reads them like picked ones. */
export async function takeDropped(files) {
  if (files.length < 2) throw new Error("Drop the robot's model and the human models together: two files or more, in any order.");
  const read = await Promise.all(files.map(readModelFile));
  const { robot } = arrange(read);
  if (!robot) throw new Error(`Each of ${listOf(files.map((f) => f.name))} holds a JSON array, the form of the human models: drop the robot's model with them.`);
  const at = read.indexOf(robot);
  const others = files.filter((_, index) => index !== at);
  $("robot-file").files = fileList([files[at]]);
  $("humans-file").files = fileList(others);
  $("example").value = "files";
  $("drop-zone").textContent = `Dropped: ${robot.name} as the robot's model, ${listOf(others.map((f) => f.name))} as the human models.`;
}

/** `files` as a FileList, to put into a file input. */
function fileList(files) {
  const transfer = new DataTransfer();
  for (const file of files) transfer.items.add(file);
  return transfer.files;
}

/** Whether the start form makes a scenario for many people rather than a session. */
const forMany = () => $("audience-many").checked;

export function renderAudience() {
  const many = forMany();
  show("scenario-fields", many);
  show("refit-field", many && $("learn").checked);
  $("start").textContent = many ? "Create the scenario" : "Start";
}

const EMPTY_VIEW = () => ({ candidates: new Set(), unachievable: new Set(), answers: new Map(), asked: null, route: null, rules: [], onChoose: null });

/** The start view: what the chosen example is, and its robot model drawn. */
export async function renderStart() {
  const example = $("example").value;
  $("example-about").textContent = ABOUT[example] || "";
  show("file-inputs", example === "files");
  let robot = null;
  let note = null;
  try {
    if (example === "files") {
      const chosen = await chosenFiles();
      robot = chosen.robot?.model ?? null;
      if (!robot) note = chosen.read.length && $("robot-file").files[0]
        ? `${chosen.read.map((f) => f.name).join(" and ")}: a JSON array, the form of the human models; choose the robot's model too to see it here.`
        : "Choose or drop the model files to see the robot's model here.";
    } else {
      page.exampleModels ||= await examples();
      robot = page.exampleModels[example].robot;
    }
  } catch (error) {
    note = String(error.message || error);
  }
  if (example !== $("example").value) return; // chosen again meanwhile
  showDrawing(page.startFrame, $("start-legend"), robot, EMPTY_VIEW(), `start:${example}:${Math.random()}`, note, "The robot's model, as the robot sees the task.");
}
