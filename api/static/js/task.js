// The task: a formula field evaluated as you type (POST /v1/evaluate, debounced), the error
// position underlined, φ in negation normal form, the simplified ψ, and the automaton of ψ over
// the scene's regions (POST /v1/automaton), listed state by state.

import { $, debounce, el, letter, replace } from "./dom.js";
import { call, showProblem } from "./api.js";

const DEBOUNCE_MS = 300;

/** Transitions of `state` as "letters → target", one entry per target state. */
function transitionsOf(automaton, state) {
  const byTarget = new Map();
  for (const [from, read, to] of automaton.transitions) {
    if (from !== state) continue;
    if (!byTarget.has(to)) byTarget.set(to, []);
    byTarget.get(to).push(letter(read));
  }
  return [...byTarget].map(([to, letters]) => `${letters.join(", ")} → ${to}`);
}

/** The automaton of `formula` over `regions`, with the run of `trace` when given. */
export function automatonOf(formula, regions, trace) {
  return call("POST", "/v1/automaton", { json: { formula, props: regions, ...(trace ? { trace } : {}) } });
}

export class Task {
  constructor() {
    this.input = $("formula");
    this.sceneId = null;
    this.regions = [];
    this.asked = 0; // answers to older requests than the last are dropped
    const later = debounce(() => this.evaluate(), DEBOUNCE_MS);
    this.input.addEventListener("input", () => {
      $("formula-echo").classList.add("stale");
      later();
    });
  }

  /** The formula to plan: the field's text, or undefined for the scene's own. */
  get formula() {
    return this.input.value.trim() ? this.input.value : undefined;
  }

  open(scene) {
    this.sceneId = scene.name;
    this.regions = scene.regions.map((r) => r.name);
    this.input.disabled = false;
    this.input.value = scene.formula || "";
    return this.evaluate();
  }

  async evaluate() {
    const asked = ++this.asked;
    const text = this.input.value;
    const body = { scene_id: this.sceneId, ...(this.formula ? { formula: text } : {}) };
    try {
      const evaluation = await call("POST", "/v1/evaluate", { json: body });
      const automaton = evaluation.simplified ? await automatonOf(evaluation.simplified, this.regions) : null;
      if (asked !== this.asked) return;
      this.showError(text, null);
      this.showEvaluation(evaluation, automaton);
    } catch (error) {
      if (asked !== this.asked) return;
      this.showError(text, error);
      this.showEvaluation(null, null);
    }
  }

  /** The service's problem, and the formula with the character at its position underlined. */
  showError(text, error) {
    showProblem($("formula-problem"), error);
    const echo = $("formula-echo");
    echo.classList.remove("stale");
    const position = error && error.problem ? error.problem.position : undefined;
    if (position === undefined) {
      echo.hidden = true;
      replace(echo);
      this.input.removeAttribute("aria-invalid");
      return;
    }
    this.input.setAttribute("aria-invalid", "true");
    const atEnd = position >= text.length;
    replace(echo,
      el("span", { class: "before" }, text.slice(0, position)),
      el("mark", { class: atEnd ? "at-fault end" : "at-fault", title: `position ${position}` },
        atEnd ? "␣" : text[position]),
      el("span", { class: "after" }, text.slice(position + 1)));
    echo.dataset.position = position;
    echo.hidden = false;
  }

  showEvaluation(evaluation, automaton) {
    $("evaluation").hidden = !evaluation;
    $("automaton").hidden = !automaton;
    if (!evaluation) return;
    $("phi").textContent = evaluation.formula ?? "— (the scene has no formula; type one)";
    $("feasible").textContent = evaluation.feasible ? "yes" : "no: a nonvalid proposition cannot be avoided";
    $("psi").textContent = evaluation.simplified ?? "null (infeasible)";
    if (!automaton) return;
    const accepting = new Set(automaton.accepting);
    $("automaton-summary").textContent = `${automaton.states} states, initial ${automaton.initial}, `
      + `accepting ${automaton.accepting.join(", ") || "none"}; letters ${automaton.letters.map(letter).join(" ")}`;
    replace($("automaton-states"), Array.from({ length: automaton.states }, (_, s) => el("tr", {
      "data-state": s, "data-accepting": String(accepting.has(s)), class: accepting.has(s) ? "accepting" : null },
    el("th", { scope: "row" }, String(s), s === automaton.initial ? " (initial)" : "", accepting.has(s) ? " ✓ accepting" : ""),
    el("td", {}, automaton.distance[s] === null ? "—"
      : `${automaton.distance[s]} letter${automaton.distance[s] === 1 ? "" : "s"}`),
    el("td", {}, transitionsOf(automaton, s).join(" · ") || "none (rejects)"))));
  }
}
