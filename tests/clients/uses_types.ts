// What a TypeScript client of the service writes, against the types
// openapi-typescript generated from openapi.yaml (target/clients/api.d.ts):
// tsc --strict must accept it, so every name and shape used here is in the
// description. Checked, not run (tests/clients/run).
import type { components, operations, paths } from "../../target/clients/api";

type Schemas = components["schemas"];

/** The body of `POST /v1/sessions` for posted models. */
export function request(robot: Schemas["Model"], humans: Schemas["Model"][]): Schemas["SessionRequest"] {
  return { robot, humans };
}

/** The question to put to a person, or why there is none. */
export function question(session: Schemas["Session"]): string {
  const query: Schemas["NextQuery"] | null = session.next_query;
  if (query === null) {
    return session.outcome === null ? `no outcome yet (${session.status})` : `finished: ${session.outcome.kind}`;
  }
  return `${query.question} (${query.explanation})`;
}

/** The answer a person gave. */
export function answer(state: string, yes: boolean): Schemas["AnswerRequest"] {
  return { state, is_subgoal: yes };
}

/** A person who does not know. */
export function notSure(state: string): Schemas["AnswerRequest"] {
  return { state, not_sure: true };
}

/** What a session's answers say of `state`: yes, no, not sure, or nothing yet. */
export function said(session: Schemas["Session"], state: string): boolean | "not sure" | null {
  const entry = session.answers.find((a) => a.state === state);
  if (!entry) return null;
  return "not_sure" in entry ? "not sure" : entry.is_subgoal;
}

/** Where a 422 points, for the form to show beside its field. */
export function fieldsAtFault(problem: Schemas["ValidationProblem"]): string[] {
  return problem.errors.map((error: Schemas["FieldError"]) => `${error.pointer}: ${error.message}`);
}

/** What a researcher reads off a scenario. */
export function figures(scenario: Schemas["Scenario"]): string {
  const first: Schemas["ConditionStats"] | undefined = scenario.stats?.conditions[0];
  const interval = first?.questions.ci95;
  return interval ? `${first?.questions.mean} questions (95% ${interval[0]} to ${interval[1]})` : "too few people yet";
}

/** The responses of answering, by status. */
export type Answered = operations["postAnswer"]["responses"]["200"]["content"]["application/json"];
export type Refused = operations["postAnswer"]["responses"]["422"]["content"]["application/problem+json"];
export type AnswersPath = paths["/v1/sessions/{id}/answers"];
