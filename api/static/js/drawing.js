// The workspace in SVG: fixed bodies, movable bodies coloured by the class the rule base gives
// them, their manipulation regions (active or not, and why), the propositional regions with the
// nonvalid ones marked by their reason, the robot, and a plan's path with its pushes.
//
// World coordinates are metres with y up; SVG's y runs down, so every y is drawn negated.
// Panning and zooming move the viewBox; strokes keep their width in pixels (CSS
// vector-effect). The robot and the movable bodies can be dragged, or moved with the keys when
// focused: the view reports the new state and whoever owns it asks the service for its κ.

import { num, svgEl } from "./dom.js";

/** Classes the legend knows; any other class the rule base may name is drawn as `k-other`. */
const KNOWN_CLASSES = ["FixedBody", "FreelyMovableBody", "ConstraintOrientedMovableBody"];
const DEGREES = 180 / Math.PI;
const KEY_STEP = 0.1; // metres an arrow key moves a body (Shift: five times as far)
const KEY_TURN = Math.PI / 12;

/** "key: value" for the fields of `record` not in `shown`: fields the service adds are shown too. */
export function otherFields(record, shown) {
  return Object.entries(record)
    .filter(([key]) => !shown.includes(key))
    .map(([key, value]) => `${key}: ${Array.isArray(value) ? value.map((v) => num(v, 3)).join(", ")
      : typeof value === "object" && value !== null ? JSON.stringify(value) : num(value, 3)}`);
}

export function describeMRegion(body, m) {
  const state = m.active ? "active" : `inactive: ${m.reason || "no reason given"}${m.by ? ` (occupied by ${m.by})` : ""}`;
  const more = otherFields(m, ["direction", "polygon", "active", "reason", "by"]);
  return `mRegion of ${body} for a push ${m.direction}: ${state}${more.length ? `; ${more.join("; ")}` : ""}`;
}

export function describeBody(name, info) {
  const pushes = info.push_directions && info.push_directions.length ? info.push_directions.join(" ") : "none";
  const more = otherFields(info, ["class", "push_directions", "mregions"]);
  return `${name}: ${info.class}; push directions ${pushes}${more.length ? `; ${more.join("; ")}` : ""}`;
}

const pose = (x, y, yaw = 0) => `translate(${x} ${-y}) rotate(${-yaw * DEGREES})`;
const points = (polygon) => polygon.map(([x, y]) => `${x},${-y}`).join(" ");

export class WorkspaceView {
  /**
   * `onMove(state)`: the robot or a body was moved by hand to make `state`.
   * `onInspect(text)`: the element under the pointer or focus, described.
   */
  constructor(svg, { onMove, onInspect }) {
    this.svg = svg;
    this.onMove = onMove;
    this.onInspect = onInspect;
    this.scene = null;
    this.svg.addEventListener("wheel", (e) => this.wheel(e), { passive: false });
    this.svg.addEventListener("pointerdown", (e) => this.pointerDown(e));
    this.svg.addEventListener("pointermove", (e) => this.pointerMove(e));
    this.svg.addEventListener("pointerup", (e) => this.pointerUp(e));
    this.svg.addEventListener("pointercancel", (e) => this.pointerUp(e));
    this.svg.addEventListener("keydown", (e) => this.key(e));
    for (const kind of ["pointerover", "focusin"]) {
      this.svg.addEventListener(kind, (e) => {
        const described = e.target.closest("[data-describe]");
        if (described) this.onInspect(described.dataset.describe);
      });
    }
  }

  /** Draw `scene` (a contract scene document) at its start, fitted to the view. */
  show(scene) {
    this.scene = scene;
    const [x0, y0, x1, y1] = scene.workspace;
    this.unit = Math.max(x1 - x0, y1 - y0) / 50; // label size and hatch spacing, in metres
    this.svg.style.setProperty("--label", `${this.unit * 1.3}px`);
    const hatch = (id) => svgEl("pattern", { id, width: this.unit, height: this.unit,
      patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" },
    svgEl("line", { x1: 0, y1: 0, x2: 0, y2: this.unit, class: "hatch-line" }));
    this.layers = Object.fromEntries(["regions", "mregions", "bodies", "path", "robot", "labels"]
      .map((name) => [name, svgEl("g", { class: `layer-${name}` })]));
    this.svg.replaceChildren(
      svgEl("defs", {}, hatch("hatch-nonvalid"), hatch("hatch-stuck")),
      svgEl("rect", { class: "workspace", x: x0, y: -y1, width: x1 - x0, height: y1 - y0,
        "data-describe": `workspace ${x0} ≤ x ≤ ${x1}, ${y0} ≤ y ≤ ${y1} (m); its boundary is a fixed wall` }),
      ...Object.values(this.layers));
    this.regions = {};
    for (const region of scene.regions) this.drawRegion(region);
    this.bodies = {};
    for (const body of scene.bodies || []) this.drawBody(body);
    this.drawRobot(scene.robot);
    this.reset();
    this.fit();
  }

  drawRegion(region) {
    const n = region.polygon.length;
    const cx = region.polygon.reduce((s, p) => s + p[0], 0) / n;
    const cy = region.polygon.reduce((s, p) => s + p[1], 0) / n;
    const shape = svgEl("polygon", { class: "region", points: points(region.polygon), "data-region": region.name,
      "data-describe": `region ${region.name}` });
    const label = svgEl("text", { class: "region-label", x: cx, y: -cy, "data-region-label": region.name }, region.name);
    this.layers.regions.append(shape);
    this.layers.labels.append(label);
    this.regions[region.name] = { shape, label };
  }

  drawBody(body) {
    const [w, h] = body.box.size;
    const group = svgEl("g", {
      class: body.movable ? "body movable" : "body fixed k-FixedBody", "data-body": body.name,
      "data-describe": body.name, tabindex: body.movable ? 0 : null, role: body.movable ? "button" : null,
      "aria-label": body.movable ? `${body.name}: drag it, or use the arrow keys, q and e` : null },
    svgEl("rect", { x: -w / 2, y: -h / 2, width: w, height: h }));
    if (body.movable) {
      group.append(svgEl("text", { class: "body-label" }, body.name));
    } else {
      group.setAttribute("transform", pose(body.box.center[0], body.box.center[1], body.box.yaw || 0));
    }
    this.layers.bodies.append(group);
    this.bodies[body.name] = { group, body };
  }

  drawRobot(robot) {
    const r = Math.max(robot.radius, this.unit / 2);
    this.robotGroup = svgEl("g", { class: "robot", tabindex: 0, role: "button",
      "aria-label": "the robot: drag it, or use the arrow keys", "data-describe": "the robot" },
    svgEl("circle", { r }), svgEl("line", { x1: 0, y1: 0, x2: r, y2: 0 }));
    this.layers.robot.append(this.robotGroup);
  }

  /** The state shown, as the service reads states: the robot and every movable body's pose. */
  state() {
    return { robot: [...this.robot], bodies: Object.fromEntries(Object.entries(this.poses).map(([k, v]) => [k, [...v]])) };
  }

  /** The scene's start state. */
  startState() {
    const bodies = {};
    for (const body of this.scene.bodies || []) {
      if (body.movable) bodies[body.name] = [body.box.center[0], body.box.center[1], body.box.yaw || 0];
    }
    return { robot: [...this.scene.robot.start], bodies };
  }

  /** Show `state` (robot and bodies; bodies left out keep their pose). */
  setState(state) {
    this.robot = [...state.robot];
    this.robotGroup.setAttribute("transform", pose(...this.robot));
    for (const [name, p] of Object.entries(state.bodies || {})) {
      const drawn = this.bodies[name];
      if (!drawn) continue;
      this.poses[name] = [...p];
      drawn.group.setAttribute("transform", pose(...p));
      const label = drawn.group.querySelector("text");
      if (label) label.setAttribute("transform", `rotate(${p[2] * DEGREES})`);
    }
  }

  /** Back to the scene's start. */
  reset() {
    this.poses = {};
    this.setState(this.startState());
  }

  /** Colour the bodies by their class and draw their mRegions, from κ's `bodies`. */
  setKnowledge(bodies) {
    this.layers.mregions.replaceChildren();
    for (const [name, info] of Object.entries(bodies)) {
      const drawn = this.bodies[name];
      if (!drawn) continue;
      const group = drawn.group;
      for (const c of [...group.classList]) if (c.startsWith("k-")) group.classList.remove(c);
      group.classList.add(KNOWN_CLASSES.includes(info.class) ? `k-${info.class}` : "k-other");
      group.classList.toggle("stuck", drawn.body.movable && info.class === "FixedBody");
      group.dataset.class = info.class;
      group.dataset.describe = describeBody(name, info);
      for (const m of info.mregions || []) {
        this.layers.mregions.append(svgEl("polygon", {
          class: `mregion ${m.active ? "active" : "inactive"}`, points: points(m.polygon),
          "data-body": name, "data-direction": m.direction, "data-active": String(m.active),
          "data-reason": m.reason, "data-by": m.by, "data-describe": describeMRegion(name, m) }));
      }
    }
  }

  /** Mark the nonvalid regions (Evaluate's `nonvalid`) with their reason. */
  setNonvalid(nonvalid) {
    const reasons = Object.fromEntries(nonvalid.map((n) => [n.proposition, n]));
    for (const [name, { shape, label }] of Object.entries(this.regions)) {
      const found = reasons[name];
      shape.classList.toggle("nonvalid", Boolean(found));
      if (found) shape.dataset.reason = found.reason; else delete shape.dataset.reason;
      shape.dataset.describe = found ? `region ${name} is nonvalid: ${found.reason}${found.detail ? ` (${found.detail})` : ""}`
        : `region ${name}: accessible`;
      const x = label.getAttribute("x");
      label.replaceChildren(svgEl("tspan", { x }, name),
        ...(found ? [svgEl("tspan", { x, dy: "1.1em", class: "reason" }, `✕ ${found.reason}`)] : []));
      label.classList.toggle("nonvalid", Boolean(found));
    }
  }

  /** Draw a plan's path: `robot` poses, `pushing[i]` whether a body moved on the step into i. */
  showPath(robot, pushing) {
    const line = (from, to, cls) => svgEl("polyline", { class: cls,
      points: robot.slice(from, to).map(([x, y]) => `${x},${-y}`).join(" ") });
    const parts = [line(0, robot.length, "path")];
    let runs = 0;
    for (let i = 1; i < robot.length; i++) {
      if (pushing[i] && !pushing[i - 1]) {
        let end = i;
        while (end < robot.length && pushing[end]) end++;
        const push = line(i - 1, end, "push");
        push.dataset.describe = `pushing, steps ${i}–${end - 1}`;
        parts.push(push);
        runs++;
      }
    }
    this.layers.path.replaceChildren(...parts);
    this.layers.path.dataset.pushRuns = runs;
  }

  clearPath() {
    this.layers.path.replaceChildren();
  }

  // --- pan and zoom -------------------------------------------------------------------------

  fit() {
    const [x0, y0, x1, y1] = this.scene.workspace;
    const margin = this.unit * 2;
    this.setView(x0 - margin, -y1 - margin, x1 - x0 + 2 * margin, y1 - y0 + 2 * margin);
  }

  setView(x, y, w, h) {
    this.view = { x, y, w, h };
    this.svg.setAttribute("viewBox", `${x} ${y} ${w} ${h}`);
  }

  /** Zoom by `factor` (> 1 zooms in) around the SVG point (cx, cy), the centre by default. */
  zoom(factor, cx = this.view.x + this.view.w / 2, cy = this.view.y + this.view.h / 2) {
    const { x, y, w, h } = this.view;
    this.setView(cx - (cx - x) / factor, cy - (cy - y) / factor, w / factor, h / factor);
  }

  svgPoint(event) {
    const point = new DOMPoint(event.clientX, event.clientY).matrixTransform(this.svg.getScreenCTM().inverse());
    return { x: point.x, y: point.y };
  }

  wheel(event) {
    if (!this.scene) return;
    event.preventDefault();
    const { x, y } = this.svgPoint(event);
    this.zoom(Math.exp(-event.deltaY * 0.0015), x, y);
  }

  // --- dragging: the robot and movable bodies, or the view ------------------------------------

  pointerDown(event) {
    if (!this.scene || event.button !== 0) return;
    const target = event.target.closest(".movable, .robot");
    const at = this.svgPoint(event);
    if (target) {
      const name = target.dataset.body;
      const current = name ? this.poses[name] : this.robot;
      this.drag = { name, dx: current[0] - at.x, dy: current[1] + at.y };
      target.focus({ preventScroll: true });
    } else {
      this.drag = { pan: true, x: event.clientX, y: event.clientY };
    }
    this.svg.setPointerCapture(event.pointerId);
    event.preventDefault();
  }

  pointerMove(event) {
    if (!this.drag) return;
    if (this.drag.pan) {
      const scale = this.svg.getScreenCTM().a; // pixels per metre
      const { x, y, w, h } = this.view;
      this.setView(x - (event.clientX - this.drag.x) / scale, y - (event.clientY - this.drag.y) / scale, w, h);
      this.drag.x = event.clientX;
      this.drag.y = event.clientY;
      return;
    }
    const at = this.svgPoint(event);
    this.moveTo(this.drag.name, at.x + this.drag.dx, -at.y + this.drag.dy);
  }

  pointerUp(event) {
    if (!this.drag) return;
    this.drag = null;
    if (this.svg.hasPointerCapture(event.pointerId)) this.svg.releasePointerCapture(event.pointerId);
  }

  /** Put the robot (name undefined) or body `name` at (x, y), turned by `turn`. */
  moveTo(name, x, y, turn = 0) {
    const current = name ? this.poses[name] : this.robot;
    const next = [x, y, current[2] + turn];
    this.setState(name ? { robot: this.robot, bodies: { [name]: next } } : { robot: next });
    this.onMove(this.state());
  }

  key(event) {
    if (!this.scene) return;
    const target = event.target.closest(".movable, .robot");
    const step = event.shiftKey ? 5 * KEY_STEP : KEY_STEP;
    const moves = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] };
    if (target) {
      const name = target.dataset.body;
      const [x, y] = name ? this.poses[name] : this.robot;
      if (moves[event.key]) {
        this.moveTo(name, x + moves[event.key][0], y + moves[event.key][1]);
      } else if (name && (event.key === "q" || event.key === "e")) {
        this.moveTo(name, x, y, event.key === "q" ? KEY_TURN : -KEY_TURN);
      } else {
        return;
      }
    } else if (event.target === this.svg) {
      const pan = this.view.w / 10;
      if (event.key === "+" || event.key === "=") this.zoom(1.25);
      else if (event.key === "-") this.zoom(0.8);
      else if (event.key === "0") this.fit();
      else if (moves[event.key]) {
        const { x, y, w, h } = this.view;
        this.setView(x + Math.sign(moves[event.key][0]) * pan, y - Math.sign(moves[event.key][1]) * pan, w, h);
      } else return;
    } else {
      return;
    }
    event.preventDefault();
  }
}
