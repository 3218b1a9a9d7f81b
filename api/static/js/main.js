// The page: the stored scenes (list, open, upload, OWL download), the knowledge of the state
// shown (POST /v1/evaluate at the scene's start, POST /v1/inference once the robot or a box is
// moved, by hand or by a plan's playback), and the task and plan panels (task.js, plan.js).
// `/?scene=ID` opens a stored scene directly.

import { $, el, num, replace } from "./dom.js";
import { call, showProblem, token } from "./api.js";
import { WorkspaceView, describeBody, otherFields } from "./drawing.js";
import { Planner } from "./plan.js";
import { Task } from "./task.js";

const MEDIA_TYPES = { yaml: "application/yaml", yml: "application/yaml", json: "application/json",
  owl: "application/rdf+xml", rdf: "application/rdf+xml", xml: "application/rdf+xml" };

let current = null; // the open scene: { id, scene, nonvalid, start }
let opening = 0; // the latest openScene call; answers to older ones are dropped

const view = new WorkspaceView($("workspace"), {
  onMove: (state) => probe(state),
  onInspect: (text) => { $("inspector").textContent = text; },
});
const task = new Task();
const planner = new Planner({ view, task, onState: (state) => probe(state) });

// --- the service and the token --------------------------------------------------------------

async function showHealth() {
  try {
    const health = await call("GET", "/health");
    $("health").textContent = `ontoplan ${health.ontoplan} · SWI-Prolog ${health.swi_prolog} · ontology `
      + `${health.ontology} · ${health.writes_enabled ? "uploads and plans need the token"
        : "this service has no API token: it refuses uploads and plans"}`;
  } catch (error) {
    $("health").textContent = `the service does not answer: ${error.message}`;
  }
}

$("token").value = token.get();
$("token").addEventListener("input", () => token.set($("token").value.trim()));

// --- scenes -----------------------------------------------------------------------------------

async function listScenes() {
  try {
    const { scenes } = await call("GET", "/v1/scenes");
    replace($("scene-list"), scenes.length ? scenes.map((s) => el("li", {},
      el("a", { href: `?scene=${encodeURIComponent(s.id)}`, "data-scene": s.id,
        "aria-current": current && current.id === s.id ? "page" : null }, s.id),
      el("span", { class: "muted" }, ` revision ${s.revision}, from ${s.source}`)))
      : el("li", { class: "muted" }, "no scenes stored yet: upload one"));
  } catch (error) {
    showProblem($("scene-problem"), error);
  }
}

async function openScene(id) {
  const asked = ++opening;
  try {
    const path = `/v1/scenes/${encodeURIComponent(id)}`;
    // the knowledge alone (it does not depend on the task): the scene's own task is the task
    // panel's to evaluate, so that a stored task that cannot be evaluated keeps no scene closed
    const [scene, evaluation] = await Promise.all([call("GET", path),
      call("POST", "/v1/evaluate", { json: { scene_id: id, formula: "true" } })]);
    if (asked !== opening) return;
    showProblem($("scene-problem"), null);
    current = { id, scene, nonvalid: evaluation.nonvalid };
    document.title = `${scene.name} · ontoplan`;
    $("scene-name").textContent = scene.name;
    Object.assign($("owl-download"), { href: `${path}/ontology`, download: `${scene.name}.owl`, hidden: false });
    for (const link of $("scene-list").querySelectorAll("a[data-scene]")) {
      if (link.dataset.scene === id) link.setAttribute("aria-current", "page"); else link.removeAttribute("aria-current");
    }
    view.show(scene);
    current.start = view.startState();
    view.setKnowledge(evaluation.bodies);
    view.setNonvalid(evaluation.nonvalid);
    showKnowledge(evaluation, current.start);
    $("probe-reset").disabled = false;
    planner.open(scene);
    await task.open(scene);
  } catch (error) {
    showProblem($("scene-problem"), error);
  }
}

$("scene-list").addEventListener("click", (event) => {
  const link = event.target.closest("a[data-scene]");
  if (!link) return;
  event.preventDefault();
  history.pushState(null, "", link.getAttribute("href"));
  openScene(link.dataset.scene);
});

window.addEventListener("popstate", () => {
  const id = new URLSearchParams(location.search).get("scene");
  if (id) openScene(id);
});

/** The media type of an uploaded file: by its extension, else by how its text begins. */
function mediaType(name, text) {
  const extension = name.split(".").pop().toLowerCase();
  if (MEDIA_TYPES[extension]) return MEDIA_TYPES[extension];
  const head = text.trimStart()[0];
  return head === "<" ? MEDIA_TYPES.owl : head === "{" ? MEDIA_TYPES.json : MEDIA_TYPES.yaml;
}

$("scene-file").addEventListener("change", () => { $("upload").disabled = !$("scene-file").files.length; });
$("upload").disabled = true;
$("upload-form").addEventListener("submit", async (event) => {
  event.preventDefault();
  const file = $("scene-file").files[0];
  if (!file) return;
  const text = await file.text();
  try {
    const stored = await call("POST", "/v1/scenes", { text, type: mediaType(file.name, text), auth: true });
    showProblem($("scene-problem"), null);
    history.pushState(null, "", `?scene=${encodeURIComponent(stored.id)}`);
    await listScenes();
    await openScene(stored.id);
  } catch (error) {
    showProblem($("scene-problem"), error);
  }
});

// --- knowledge of the state shown ------------------------------------------------------------

/** κ of `state` asked one request at a time: while one is out, only the latest state waits. */
const probe = (() => {
  let waiting = null;
  let busy = false;
  return async (state) => {
    waiting = state;
    if (busy) return;
    busy = true;
    while (waiting) {
      const asked = waiting;
      const scene = current;
      waiting = null;
      try {
        const kappa = await call("POST", "/v1/inference",
          { json: { scene_id: scene.id, state: asked, previous: scene.start } });
        if (scene === current) {
          showProblem($("probe-problem"), null);
          view.setKnowledge(kappa.bodies);
          showKnowledge(kappa, asked);
        }
      } catch (error) {
        showProblem($("probe-problem"), error);
      }
    }
    busy = false;
  };
})();

$("probe-reset").addEventListener("click", () => {
  planner.pause();
  view.reset();
  probe(view.state());
});

/** Where the state differs from the scene's start, in words. */
function describeState(state) {
  const start = current.start;
  const moved = [];
  const far = (a, b) => a.some((v, i) => Math.abs(v - b[i]) > 1e-9);
  if (far(state.robot.slice(0, 2), start.robot.slice(0, 2))) {
    moved.push(`the robot at (${num(state.robot[0])}, ${num(state.robot[1])})`);
  }
  for (const [name, pose] of Object.entries(state.bodies)) {
    if (far(pose, start.bodies[name])) {
      moved.push(`${name} at (${num(pose[0])}, ${num(pose[1])}), turned ${num(pose[2] * 180 / Math.PI, 0)}°`);
    }
  }
  return moved.length ? `State: ${moved.join("; ")}; the rest as at the start.` : "State: the scene's start.";
}

/** κ's bodies as a table (movable ones; fixed ones counted), and its changes. */
function showKnowledge(kappa, state) {
  $("kappa").hidden = false;
  $("kappa-state").textContent = describeState(state);
  const declared = Object.fromEntries((current.scene.bodies || []).map((b) => [b.name, b]));
  const rows = [];
  let fixed = 0;
  for (const [name, info] of Object.entries(kappa.bodies)) {
    if (!declared[name] || !declared[name].movable) {
      fixed++;
      continue;
    }
    const mregions = info.mregions || [];
    const active = mregions.filter((m) => m.active).map((m) => m.direction);
    rows.push(el("tr", { "data-body": name, "data-class": info.class, tabindex: 0, "data-describe": describeBody(name, info) },
      el("th", { scope: "row" }, name),
      el("td", { class: "class-name" }, info.class),
      el("td", {}, (info.push_directions || []).join(" ") || "none"),
      el("td", {}, `${active.length} of ${mregions.length}${active.length ? `: ${active.join(" ")}` : ""}`),
      el("td", {}, otherFields(info, ["class", "push_directions", "mregions"]).join("; "))));
  }
  rows.push(el("tr", { class: "muted" }, el("td", { colspan: 5 }, `and ${fixed} fixed bodies (FixedBody)`)));
  replace($("body-table"), rows);
  replace($("nonvalid-list"), current.nonvalid.length
    ? current.nonvalid.map((n) => el("li", { "data-region": n.proposition, "data-reason": n.reason },
      el("strong", {}, n.proposition), ` is nonvalid: ${n.reason}`, n.detail ? ` (${n.detail})` : ""))
    : el("li", { class: "muted" }, "every region is accessible"));
  const changes = kappa.changes || [];
  replace($("change-list"), changes.length ? changes.map((c) => el("li", { "data-body": c.body },
    el("strong", {}, c.body), `: ${c.from ?? "?"} → ${c.to}`,
    c.activated && c.activated.length ? `; mRegions activated ${c.activated.join(" ")}` : "",
    c.deactivated && c.deactivated.length ? `; deactivated ${c.deactivated.join(" ")}` : "",
    ...otherFields(c, ["body", "from", "to", "activated", "deactivated"]).map((f) => `; ${f}`)))
    : el("li", { class: "muted" }, "none"));
}

$("kappa").addEventListener("focusin", (event) => {
  const row = event.target.closest("[data-describe]");
  if (row) $("inspector").textContent = row.dataset.describe;
});

// --- zoom buttons and start-up ---------------------------------------------------------------

$("zoom-in").addEventListener("click", () => view.scene && view.zoom(1.25));
$("zoom-out").addEventListener("click", () => view.scene && view.zoom(0.8));
$("zoom-fit").addEventListener("click", () => view.scene && view.fit());

showHealth();
listScenes().then(() => {
  const id = new URLSearchParams(location.search).get("scene");
  if (id) openScene(id);
});
