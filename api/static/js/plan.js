// Plan jobs: POST /v1/plans starts one, GET /v1/plans/{id} is polled for its live progress and
// then its plan, DELETE cancels. A finished plan's trajectory (its `trajectory` download) is
// played back on the drawing, its trace followed through the automaton of ψ, and its files
// offered for download. A job asked to execute its plan in sampled worlds (`worlds`) reports
// each world as it is done, and the plan's `execution` is listed world by world.

import { $, el, letter, num, replace } from "./dom.js";
import { call, ServiceProblem, showProblem } from "./api.js";
import { automatonOf } from "./task.js";

const POLL_MS = 400;
const FINAL = ["done", "failed", "cancelled"];
const DOWNLOADS = [["picture", "plan.png"], ["animation", "plan.gif"], ["trajectory", "trajectory.json"]];

export class Planner {
  /** `view`: the WorkspaceView; `task`: the Task; `onState(state)`: a played-back state is shown. */
  constructor({ view, task, onState }) {
    this.view = view;
    this.task = task;
    this.onState = onState;
    this.job = null;
    this.trajectory = null;
    $("plan-form").addEventListener("submit", (event) => {
      event.preventDefault();
      this.start();
    });
    $("plan-cancel").addEventListener("click", () => this.cancel());
    $("play").addEventListener("click", () => (this.playing ? this.pause() : this.play()));
    $("frame").addEventListener("input", () => {
      this.pause();
      this.showFrame(Number($("frame").value));
    });
  }

  open(scene) {
    this.scene = scene;
    this.stopPolling();
    this.pause();
    this.job = null;
    this.trajectory = null;
    $("plan-start").disabled = false;
    $("plan-cancel").disabled = true;
    $("plan-progress").hidden = true;
    $("plan-result").hidden = true;
    $("playback").hidden = true;
    showProblem($("plan-problem"), null);
  }

  async start() {
    const request = {
      scene_id: this.scene.name, seed: Number($("seed").value), time_limit: Number($("time-limit").value),
      knowledge: $("knowledge").checked, planner: $("planner").value,
      ...(this.task.formula ? { formula: this.task.formula } : {}),
    };
    const worlds = Number($("worlds").value);
    if (worlds > 0) {
      Object.assign(request, { worlds, model_error: Number($("model-error").value) / 100,
        pose_error: Number($("pose-error").value) / 100 });
    }
    try {
      const { id } = await call("POST", "/v1/plans", { json: request, auth: true });
      showProblem($("plan-problem"), null);
      this.pause();
      this.trajectory = null;
      this.view.clearPath();
      $("playback").hidden = true;
      $("plan-result").hidden = true;
      this.job = { id, status: "queued" };
      this.renderProgress(this.job);
      $("plan-progress").scrollIntoView({ block: "nearest" });
      this.poll();
    } catch (error) {
      showProblem($("plan-problem"), error);
    }
  }

  async poll() {
    this.stopPolling();
    const id = this.job.id;
    try {
      const job = await call("GET", `/v1/plans/${id}`);
      if (!this.job || this.job.id !== id) return;
      this.job = job;
      this.renderProgress(job);
      if (FINAL.includes(job.status)) {
        await this.finished(job);
        return;
      }
    } catch (error) {
      showProblem($("plan-problem"), error);
    }
    this.timer = setTimeout(() => this.poll(), POLL_MS);
  }

  stopPolling() {
    clearTimeout(this.timer);
  }

  async cancel() {
    if (!this.job) return;
    try {
      this.renderProgress(await call("DELETE", `/v1/plans/${this.job.id}`, { auth: true }));
    } catch (error) {
      showProblem($("plan-problem"), error);
    }
  }

  renderProgress(job) {
    const running = !FINAL.includes(job.status);
    $("plan-start").disabled = running;
    $("plan-cancel").disabled = !running;
    $("plan-progress").hidden = false;
    $("plan-status").textContent = `${job.id}: ${job.status}`;
    $("plan-status").dataset.status = job.status;
    const progress = job.progress || {};
    $("plan-elapsed").textContent = progress.elapsed === undefined ? "—" : `${num(progress.elapsed, 1)} s`;
    $("plan-tree").textContent = progress.tree_size ?? "—";
    $("plan-lead").textContent = progress.lead ? progress.lead.map(letter).join(" → ") : "—";
    $("plan-distance").textContent = progress.distance ?? "—";
    const world = progress.execution;
    $("plan-execution-progress").textContent = world
      ? `world ${world.world} of ${world.worlds} done: ${world.succeeded ? "succeeded" : `failed (${world.reason})`}`
      : "—";
  }

  async finished(job) {
    if (job.status === "failed") {
      showProblem($("plan-problem"), new ServiceProblem(job.error));
      return;
    }
    if (job.status !== "done") return;
    const plan = job.plan;
    $("plan-result").hidden = false;
    $("plan-solved").textContent = plan.solved ? "yes" : `no${plan.reason ? ` (${plan.reason})` : ""}`;
    $("plan-certified").textContent = plan.certified ? "yes: replayed from the start, the trace satisfies φ" : "no";
    $("plan-certified").dataset.certified = plan.certified;
    $("plan-time").textContent = `${num(plan.planning_time, 2)} s`;
    $("plan-pushes").textContent = plan.pushes;
    $("plan-length").textContent = `${num(plan.path_length, 2)} m`;
    $("plan-queries").textContent = plan.kb_queries;
    replace($("plan-downloads"), DOWNLOADS.filter(([key]) => plan[key])
      .map(([key, name]) => el("a", { href: plan[key], download: name }, name)));
    replace($("plan-trace"));
    this.showExecution(plan.execution);
    $("plan-result").scrollIntoView({ block: "nearest" });
    if (!plan.solved) return;
    try {
      const [trajectory, run] = await Promise.all([
        call("GET", plan.trajectory),
        automatonOf(plan.simplified, this.scene.regions.map((r) => r.name), plan.trace)]);
      this.showTrace(plan.trace, run);
      this.load(trajectory);
    } catch (error) {
      showProblem($("plan-problem"), error);
    }
  }

  /** The plan's `execution` (null: none was asked for): the counts, then one item per world. */
  showExecution(execution) {
    $("plan-execution").hidden = !execution;
    if (!execution) return;
    const n = execution.worlds;
    $("exec-closed").textContent = `${execution.succeeded}/${n} worlds succeeded`;
    $("exec-open").textContent = `${execution.open_loop_succeeded}/${n} worlds (the plan replayed blindly)`;
    $("exec-replans").textContent = `median ${execution.replans.median ?? "—"}, max ${execution.replans.max ?? "—"}`;
    $("exec-time").textContent = execution.time_median === null ? "—" : `${num(execution.time_median, 2)} s`;
    replace($("exec-worlds"), execution.records.map((r) => el("li", {
      "data-world": String(r.world), "data-succeeded": String(r.succeeded),
      "data-open-loop": String(r.open_loop_succeeded) },
      el("strong", {}, `world ${r.world}: `),
      r.succeeded ? "succeeded" : `failed, ${r.reason}${r.detail ? `: ${r.detail}` : ""}`,
      ` (${r.replans} re-plans, ${num(r.time, 2)} s); open loop ${r.open_loop_succeeded ? "succeeded" : "failed"}`)));
  }

  showTrace(trace, automaton) {
    const accepting = new Set(automaton.accepting);
    replace($("plan-trace"), trace.map((read, i) => {
      const state = automaton.run[i];
      const accepts = accepting.has(state);
      return el("li", { "data-letter": read, "data-state": state, "data-accepting": String(accepts) },
        el("strong", {}, letter(read)), " → state ", state === null ? "rejected" : String(state),
        accepts ? " ✓ accepting" : "");
    }));
  }

  // --- playback -------------------------------------------------------------------------------

  load(trajectory) {
    this.trajectory = trajectory;
    this.view.showPath(trajectory.robot, trajectory.pushing);
    $("frame").max = trajectory.robot.length - 1;
    $("playback").hidden = false;
    this.showFrame(0);
  }

  stateAt(i) {
    const t = this.trajectory;
    const robot = t.robot[i];
    return { robot: [robot[0], robot[1], robot[2] ?? 0],
      bodies: Object.fromEntries(Object.entries(t.bodies).map(([name, track]) => [name, track[i]])) };
  }

  showFrame(i) {
    this.frame = i;
    $("frame").value = i;
    $("frame-label").textContent = `${i} of ${this.trajectory.robot.length - 1}, t = ${num(i * this.trajectory.dt, 2)} s`;
    const state = this.stateAt(i);
    this.view.setState(state);
    this.onState(state);
  }

  play() {
    if (!this.trajectory) return;
    if (this.frame >= this.trajectory.robot.length - 1) this.showFrame(0);
    this.playing = true;
    $("play").textContent = "Pause";
    let last = null; // the time of the previous animation frame
    let position = this.frame;
    const tick = (now) => {
      if (!this.playing) return;
      position += ((now - (last ?? now)) / 1000) * Number($("speed").value) / this.trajectory.dt;
      last = now;
      const end = this.trajectory.robot.length - 1;
      this.showFrame(Math.min(end, Math.floor(position)));
      if (position >= end) this.pause();
      else requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  pause() {
    this.playing = false;
    $("play").textContent = "Play";
  }
}
