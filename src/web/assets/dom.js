// The page's DOM helpers, shared by its parts.

/** The element with id `id`. */
export const $ = (id) => document.getElementById(id);

/** Shows or hides the element with id `id`. */
export function show(id, visible) {
  $(id).hidden = !visible;
}

/** Makes a drawn candidate choosable by pointer and keyboard. */
export function choosable(group, state, label, view) {
  if (!view.onChoose || !view.candidates.has(state) || view.answers.has(state)) return;
  group.setAttribute("role", "button");
  group.setAttribute("tabindex", "0");
  group.setAttribute("aria-label", `Answer about ${label}`);
  group.setAttribute("data-candidate", state);
  group.style.cursor = "pointer";
  group.addEventListener("click", () => view.onChoose(state));
  // Enter acts on key down, Space on key up, as buttons do: a dialog
  // opened on Space's key down would take that key's release as a press.
  group.addEventListener("keydown", (event) => {
    if (event.key === "Enter") {
      event.preventDefault();
      view.onChoose(state);
    } else if (event.key === " ") {
      event.preventDefault();
    }
  });
  group.addEventListener("keyup", (event) => {
    if (event.key === " ") {
      event.preventDefault();
      view.onChoose(state);
    }
  });
}
