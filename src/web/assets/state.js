// What the page holds between events, in one object so that what changes
// is found in one place, and what it keeps for this tab.

/** What the page holds between events: one object, so that what changes is found in one place. */
export const page = {
  following: null, // the id of the session being followed
  current: null, // {id, body, request, etag, questions, shown}
  stepIndex: 0, // the stage of the policy shown
  pendingAction: null, // retried after a token is given
  fileNames: { robot: null, humans: [] }, // the files the models of "My own model files" came from
  exampleModels: null,
  startFrame: null,
  sessionFrame: null,
  scenarioFrame: null,
  joining: null, // the scenario a session is being started from
  choosing: null, // the candidate the in-page choice is about
};

/** Where this tab keeps the models of session `id`, so a reload draws it again. */
export const MODEL_KEY = (id) => `implicit-goals:model:${id}`;

/** Keeps `value` for this tab, where its storage has room. */
export function store(key, value) {
  try {
    sessionStorage.setItem(key, value);
  } catch { /* too large for this tab's storage: fetched again when needed */ }
}
