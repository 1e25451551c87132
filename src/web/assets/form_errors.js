// What went wrong with a request, shown where a person looks for it: a
// list above the form, and each option's error at its field.

import { ApiError } from "./api.js";
import { $, show } from "./dom.js";
import { page } from "./state.js";

/** The options' fields, by their names in the API, with their names on the page. */
export const FIELDS = {
  achievement: "Achievement",
  strategy: "Strategy",
  discount: "Discount",
  prior: "Prior",
  cost: "Cost of one question",
  question_price: "Price of a question",
};

export function clearFieldErrors() {
  for (const field of Object.keys(FIELDS)) setFieldError(field, null);
}

export function setFieldError(field, message) {
  const input = $(field);
  const slot = $(`${field}-error`);
  if (!input || !slot) return false;
  slot.textContent = message || "";
  slot.hidden = !message;
  if (message) input.setAttribute("aria-invalid", "true");
  else input.removeAttribute("aria-invalid");
  return true;
}

export function showErrors(error) {
  const list = $("error-list");
  list.replaceChildren();
  // The service refused it, or the page could not send it at all.
  $("errors-title").textContent = error instanceof ApiError ? "The request was refused"
    : error instanceof TypeError ? "The service could not be reached" : error.title || "Nothing was sent";
  let sentences;
  if (error instanceof ApiError && error.errors.length) {
    // Errors about an option go to its field as well.
    sentences = error.errors.map((e) => {
      const field = /^\/options\/([a-z_]+)$/.exec(e.pointer || "")?.[1];
      if (field && setFieldError(field, sentence(e.message))) return `${FIELDS[field]}: ${e.message}`;
      return `${e.pointer || "the body"}${fileOf(e.pointer)}: ${e.message}`;
    });
  } else {
    sentences = error instanceof ApiError ? error.sentences : [String(error.message || error)];
  }
  for (const words of sentences) {
    const item = document.createElement("li");
    item.textContent = words;
    list.appendChild(item);
  }
  show("errors", true);
  // Where it came from may be far down the page (Start, on a phone).
  $("errors").scrollIntoView({ block: "start" });
  $("errors").focus({ preventScroll: true });
}

/** " (in robot.json)" where a pointer lands in a model that came from a file. */
function fileOf(pointer) {
  if ($("example").value !== "files") return "";
  const [, part, index] = /^\/(robot|humans)(?:\/(\d+))?(?:\/|$)/.exec(pointer || "") || [];
  let name = null;
  if (part === "robot") name = page.fileNames.robot;
  else if (part === "humans") name = index === undefined ? [...new Set(page.fileNames.humans)].join(", ") : page.fileNames.humans[Number(index)];
  return name ? ` (in ${name})` : "";
}

/** "the discount must be…" as a sentence: capital first, full stop last. */
function sentence(message) {
  const text = String(message).trim();
  const capital = text.charAt(0).toUpperCase() + text.slice(1);
  return /[.!?]$/.test(capital) ? capital : `${capital}.`;
}

export function clearErrors() {
  show("errors", false);
}

/** Runs `action`; a 401 asks for the token and runs it again after. */
export async function guarded(action) {
  try {
    clearErrors();
    await action();
  } catch (error) {
    if (error instanceof ApiError && error.status === 401) {
      page.pendingAction = action;
      show("token-panel", true);
      $("token-input").focus();
    } else {
      showErrors(error);
    }
  }
}
