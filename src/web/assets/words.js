// Numbers, lists and outcomes in words for a person: numbers with at most
// three significant digits, lists of labels that stay readable when a
// label holds commas, and the sentences that say what a policy does.

/** `x` with at most three significant digits ("0.333", "0.9", "1e-7"). */
export function short(x) {
  if (typeof x !== "number" || !Number.isFinite(x)) return String(x);
  if (x === 0) return "0";
  return String(Number(x.toPrecision(3)));
}

/** A probability in words: never "1" for one that is not. */
export function chance(p) {
  if (p >= 1) return "1";
  const said = short(p);
  return said === "1" ? "more than 0.999" : said;
}

/** Whether labels must be quoted to be told apart in a list. */
function needsQuotes(labels) {
  // A comma, or a word that joins, inside a label would read as the list's own.
  return labels.some((label) => /[,;&]|\b(and|or|then)\b/i.test(label));
}

/** A quoting function for one list of labels: all quoted, or none. */
export function quoter(labels) {
  return needsQuotes(labels) ? (label) => `\u201c${label}\u201d` : (label) => label;
}

/** "a", "a and b", "a, b and c"; each label quoted where one holds a comma or "and". */
export function listOf(labels, conjunction = "and") {
  const q = quoter(labels);
  const items = labels.map(q);
  if (items.length <= 1) return items.join("");
  return `${items.slice(0, -1).join(", ")} ${conjunction} ${items[items.length - 1]}`;
}

/** "in 4 steps", "in about 4.2 steps", or "" when unknown. */
export function stepsText(expected) {
  if (typeof expected !== "number" || !Number.isFinite(expected)) return "";
  const whole = Math.round(expected);
  if (Math.abs(expected - whole) < 1e-9) return `in ${whole} ${whole === 1 ? "step" : "steps"}`;
  const about = expected < 10 ? Math.round(expected * 10) / 10 : Math.round(expected);
  return `in about ${about} steps`;
}

/** "1 question", "0.5 questions", "2 questions": an expected number of them. */
export function questionsWord(expected) {
  const said = short(expected);
  return `${said} ${Number(said) === 1 ? "question" : "questions"}`;
}

const LONGEST_ROUTE_SAID = 12;

/**
 * The sentence of a policy's route: "From your hotel, the route passes the
 * main street, then the river bridge, and reaches the museum with
 * probability 0.97 in about 4.2 steps." `policy` carries `route`,
 * `reach_probability` and `expected_steps`; null when it has no route.
 */
export function routeSentence(policy) {
  const route = Array.isArray(policy?.route) ? policy.route : null;
  if (!route || route.length === 0) return null;
  const labels = route.map((step) => step.label ?? step.state);
  const q = quoter(labels);
  // A cell's coordinates or a bare number say nothing of what the place is:
  // the route's ends are then named for what they are.
  const bare = labels.every((label) => /^(\d+|row \d+, column \d+)$/.test(label));
  const start = bare ? `the start at ${q(labels[0])}` : q(labels[0]);
  const goal = bare ? `the goal at ${q(labels[labels.length - 1])}` : q(labels[labels.length - 1]);
  const middle = labels.slice(1, -1).map(q);
  const p = policy.reach_probability;
  let way;
  if (labels.length === 1) way = `The route starts and ends at ${start}`;
  else if (middle.length === 0) way = `From ${start}, the route goes straight to ${goal}`;
  else if (middle.length === 1) way = `From ${start}, the route passes ${middle[0]} and reaches ${goal}`;
  else if (middle.length <= LONGEST_ROUTE_SAID) way = `From ${start}, the route passes ${middle.join(", then ")}, and reaches ${goal}`;
  else way = `From ${start}, the route passes ${middle.length} places (listed and drawn below) and reaches ${goal}`;
  if (typeof p !== "number") return `${way}.`;
  if (p <= 0) return `${way}, but it never gets there.`;
  const steps = stepsText(policy.expected_steps);
  return `${way} with probability ${chance(p)}${steps ? ` ${steps}` : ""}.`;
}

/** "Value 0.815: ..." with what it means, for the discount of the session. */
export function valueSentence(value, discount, goal, exact) {
  const percent = typeof discount === "number" ? short((1 - discount) * 100) : null;
  const meaning = percent
    ? `the chance of reaching ${goal}, counted ${percent}% less for every step it takes (1 is best)`
    : `the chance of reaching ${goal}, counted less for every step it takes (1 is best)`;
  const order = exact === false
    ? " The policy takes the places to keep in one fixed order; another order could score a little higher."
    : "";
  return `Value ${short(value)}: ${meaning}.${order}`;
}

/** What the planner is doing while it computes, in plain words. */
export const PHASES = {
  bottlenecks: "finding the places that every route passes in some way you might see the task",
  achievability: "checking which of those places the robot can pass together",
  strategy: "planning the fewest questions to ask you",
};

/** How far a computation has come, to follow "Computing": ": {phase} (step 1 of 2)", or nothing before its first report. */
export function progressWords(progress) {
  return progress ? `: ${PHASES[progress.phase] || progress.phase} (step ${progress.done} of ${progress.total})` : "";
}

/** A difference of means as a researcher writes it: one decimal, two figures below 0.1. */
function figure(x) {
  if (x === 0) return "0";
  return Math.abs(x) >= 0.1 ? x.toFixed(1) : String(Number(x.toPrecision(2)));
}

/**
 * A condition against the first, in one sentence a researcher can paste:
 * "learned asked 1.2 fewer questions per person than declared (95%
 * interval 0.8 to 1.6; 100 and 98 people)". `entry`: one of
 * `stats.comparison`; `finished`: the finished sessions by condition name.
 */
export function comparisonSentence(entry, finished) {
  const { condition, against, difference, ci95 } = entry;
  const people = `${finished.get(condition) ?? 0} and ${finished.get(against) ?? 0} ${finished.get(against) === 1 ? "person" : "people"}`;
  if (difference == null) return `${condition} and ${against} cannot be compared until each has a finished session (${people} so far).`;
  const fewer = difference < 0;
  const size = Math.abs(difference);
  // The interval of the decrease, for "fewer": the difference's, negated.
  const interval = ci95 && (fewer ? [-ci95[1], -ci95[0]] : ci95);
  const said = interval ? `95% interval ${figure(interval[0])} to ${figure(interval[1])}; ${people}` : `no interval until each has two finished sessions; ${people}`;
  if (difference === 0) return `${condition} asked as many questions per person as ${against} (${said}).`;
  return `${condition} asked ${figure(size)} ${fewer ? "fewer" : "more"} ${size === 1 ? "question" : "questions"} per person than ${against} (${said}).`;
}
