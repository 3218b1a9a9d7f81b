// The service's public HTTP API, as any REST client calls it (api/README.md). Failures arrive
// as application/problem+json (RFC 9457) and are thrown as ServiceProblem, whose `problem` is
// the service's own answer: the page shows it as given, with the field or position at fault.

import { el, replace } from "./dom.js";

const TOKEN_KEY = "ontoplan.token";

export class ServiceProblem extends Error {
  constructor(problem) {
    super(problem.detail || problem.title);
    this.problem = problem;
  }
}

/** The bearer token typed into the page, kept for this browser tab only. */
export const token = {
  get: () => sessionStorage.getItem(TOKEN_KEY) || "",
  set: (value) => (value ? sessionStorage.setItem(TOKEN_KEY, value) : sessionStorage.removeItem(TOKEN_KEY)),
};

/**
 * Call the service. `json` is sent as JSON, `text` with `type`; `auth` adds the token.
 * Resolves to the parsed JSON answer (null for 204), rejects with ServiceProblem.
 */
export async function call(method, path, { json, text, type, auth = false, signal } = {}) {
  const headers = { Accept: "application/json, application/problem+json" };
  let body;
  if (json !== undefined) {
    headers["Content-Type"] = "application/json";
    body = JSON.stringify(json);
  } else if (text !== undefined) {
    headers["Content-Type"] = type;
    body = text;
  }
  if (auth && token.get()) headers.Authorization = `Bearer ${token.get()}`;
  let response;
  try {
    response = await fetch(path, { method, headers, body, signal });
  } catch (error) {
    if (error.name === "AbortError") throw error;
    throw new ServiceProblem({ title: "Service unreachable", status: 0,
      detail: `the service did not answer (${error.message})` });
  }
  if (response.status === 204) return null;
  const type_ = response.headers.get("Content-Type") || "";
  if (!response.ok) {
    if (type_.includes("json")) throw new ServiceProblem(await response.json());
    throw new ServiceProblem({ title: response.statusText, status: response.status,
      detail: (await response.text()).slice(0, 300) });
  }
  return type_.includes("json") ? response.json() : response.text();
}

/** Show a problem in `box` as the service gave it (title, detail, field, position, every field at fault). */
export function showProblem(box, error) {
  if (!error) {
    box.hidden = true;
    replace(box);
    return;
  }
  const problem = error instanceof ServiceProblem ? error.problem
    : { title: "Error in the page", detail: String(error && error.message || error) };
  const lines = [el("strong", {}, problem.status ? `${problem.title} (${problem.status})` : problem.title),
    el("p", { class: "detail" }, problem.detail || "")];
  if (problem.field !== undefined) lines.push(el("p", {}, "at fault: ", el("code", { class: "field" }, problem.field)));
  if (problem.position !== undefined && problem.field !== `position ${problem.position}`) {
    lines.push(el("p", {}, `position ${problem.position}`));
  }
  if (problem.predicate !== undefined) lines.push(el("p", {}, "predicate: ", el("code", {}, problem.predicate)));
  if (Array.isArray(problem.errors) && problem.errors.length > 1) {
    lines.push(el("ul", {}, problem.errors.map((e) => el("li", {}, el("code", {}, e.field), `: ${e.message}`))));
  }
  replace(box, lines);
  box.hidden = false;
}
