"""OMPL's own control planners (RRT, KPIECE1, EST) on the same problem, for comparison.

The OMPL Python wheel (2.0.1) has no LTL planner, and its planners cannot hold Python objects in
their states, so the hybrid state (robot, bodies, automaton state) lives in a side table kept
here: an OMPL state is (x, y) of the robot, for distances and projections, plus the index of its
row in the table, a subspace of weight 0. A row holds the world snapshot, the automaton state,
the triangle and the row it was propagated from. OMPL propagates one step of `system.dt` at a
time (`propagateWhileValid`); each step calls `System.propagate(snapshot, control, 1)`, steps
the automaton when the region letter changes, and appends a row; a step the system refuses, or
one to automaton rejection, yields a row that the validity checker refuses; samples the planners
steer toward have no row and are valid anywhere in the free workspace. The goal is "the
automaton accepts" (a `GoalRegion` whose distance is the automaton's letters to acceptance).
KPIECE1 and EST need a projection: (x + z · (workspace width + 1), y), i.e. the robot position
in one copy of the workspace per automaton state, so that coverage is counted per automaton
state. Controls are OMPL's uniform samples in `system.control_bounds`.

A run is reproducible only as far as OMPL is: its RNG is seeded with `seed`, but its planners
stop on time, not on a count.
"""

from __future__ import annotations

import gc
import time
from typing import Callable

from planner_backend.search.ltl_planner import PROGRESS_PERIOD, PlanResult
from planner_backend.search.product_graph import ProductGraph
from planner_backend.system import PlanStats

PLANNERS = ("rrt", "kpiece1", "est")
#: Bound of the table-index coordinate (it is never sampled meaningfully; weight 0).
INDEX_BOUND = 1e15


def solve_with_ompl(name: str, system, decomposition, automaton, seed: int = 0, time_limit: float = 60.0,
                    progress: Callable[[dict], None] | None = None,
                    should_stop: Callable[[], bool] | None = None) -> PlanResult:
    """Plan with OMPL's control planner `name` (one of PLANNERS); the answer has the shape of
    `LTLPlanner.solve`'s."""
    if name not in PLANNERS:
        raise ValueError(f"unknown OMPL planner {name!r} (known: {', '.join(PLANNERS)})")
    run = _Run(system, decomposition, automaton, seed, progress, should_stop)
    try:
        return run.solve(name, time_limit)
    finally:
        # OMPL holds our callbacks, goal and projection, which hold the run: a cycle through
        # C++ that Python's collector cannot see. Dropping the run's side of it frees OMPL's.
        run.__dict__.clear()
        gc.collect()


class _Run:
    """One OMPL planning run and its side table of hybrid states."""

    def __init__(self, system, decomposition, automaton, seed, progress, should_stop):
        from ompl import base as ob, control as oc, util as ou

        self.ob, self.oc = ob, oc
        self.system, self.decomposition = system, decomposition
        self.graph = ProductGraph(decomposition, automaton)
        self.labels = decomposition.label_index.tolist()
        self.progress, self.should_stop = progress, should_stop
        self.stats = PlanStats()
        # the side table: one row per propagated step
        self.snapshot: list = []
        self.z: list[int] = []
        self.triangle: list[int] = []
        self.parent: list[int] = []
        self.pushed: list[int] = []
        self.best_distance = float("inf")  # the least letters-to-acceptance of any row

        ou.setLogLevel(ou.LOG_NONE)  # OMPL complains when reseeded in one process
        ou.RNG.setSeed(seed + 1)  # OMPL refuses seed 0
        ou.setLogLevel(ou.LOG_WARN)

        xmin, ymin, xmax, ymax = decomposition.workspace
        self.stride = xmax - xmin + 1.0
        space = ob.CompoundStateSpace()
        position = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, xmin), bounds.setHigh(0, xmax), bounds.setLow(1, ymin), bounds.setHigh(1, ymax)
        position.setBounds(bounds)
        index = ob.RealVectorStateSpace(1)
        index_bounds = ob.RealVectorBounds(1)
        index_bounds.setLow(0.0), index_bounds.setHigh(INDEX_BOUND)
        index.setBounds(index_bounds)
        space.addSubspace(position, 1.0)
        space.addSubspace(index, 0.0)
        self.projection = _projection_class(ob)(space, self)
        space.registerDefaultProjection(self.projection)

        if not hasattr(system, "control_bounds"):
            raise ValueError(f"{type(system).__name__} has no control_bounds, which OMPL's control space needs")
        low, high = system.control_bounds
        controls = oc.RealVectorControlSpace(space, len(low))
        control_bounds = ob.RealVectorBounds(len(low))
        for i, (lo, hi) in enumerate(zip(low, high)):
            control_bounds.setLow(i, lo), control_bounds.setHigh(i, hi)
        controls.setBounds(control_bounds)
        self.control_dim = len(low)

        si = oc.SpaceInformation(space, controls)
        si.setStatePropagator(self._propagate)
        si.setStateValidityChecker(self._valid)
        si.setPropagationStepSize(system.dt)
        si.setMinMaxControlDuration(system.min_steps, system.max_steps)
        si.setup()
        self.space, self.si = space, si

    # --- the side table -------------------------------------------------------------------

    def _row(self, state) -> int:
        k = state[1][0]
        return int(k) if 0 <= k < len(self.z) and k == int(k) else -1

    def _add_row(self, snapshot, z, triangle, parent, pushed, out):
        self.snapshot.append(snapshot)
        self.z.append(z)
        self.triangle.append(triangle)
        self.parent.append(parent)
        self.pushed.append(pushed)
        if z >= 0:
            self.best_distance = min(self.best_distance, self.graph.distance[z])
        x, y = self.system.position(snapshot)
        out[0][0], out[0][1] = x, y
        out[1][0] = len(self.z) - 1

    def _propagate(self, start, control, duration, result):
        """One step of `system.dt` from the row of `start` into a new row in `result`."""
        k = self._row(start)
        snapshot, z, t = self.snapshot[k], self.z[k], self.triangle[k]
        if z < 0:  # OMPL propagates from valid states only; keep refusing if it ever does not
            self._add_row(snapshot, -1, t, k, 0, result)
            return
        step = self.system.propagate(snapshot, tuple(control[i] for i in range(self.control_dim)), 1)
        self.stats.kb_queries += step.kb_queries
        self.stats.pushes += step.pushes
        if not step.states:
            self._add_row(snapshot, -1, t, k, 0, result)
            return
        new = step.states[0]
        t2 = self.decomposition.locate(*self.system.position(new), t)
        if t2 < 0:
            z2 = -1
        elif self.labels[t2] == self.labels[t]:
            z2 = z
        else:
            z2 = self.graph.next_state[z][self.labels[t2]]
        self._add_row(new, z2, t2, k, step.pushes, result)

    def _valid(self, state) -> bool:
        """A row's state is valid when the system and the automaton accepted its step. A state
        without a row is a sample the planner steers toward (EST asks that they be valid): it
        is valid in the free workspace."""
        k = self._row(state)
        if k >= 0:
            return self.z[k] >= 0
        return self.decomposition.locate(state[0][0], state[0][1]) >= 0

    def distance_to_acceptance(self, state) -> float:
        k = self._row(state)
        return self.graph.distance[self.z[k]] if k >= 0 and self.z[k] >= 0 else float("inf")

    # --- planning -------------------------------------------------------------------------

    def solve(self, name: str, time_limit: float) -> PlanResult:
        ob, oc = self.ob, self.oc
        begin = time.perf_counter()
        start_snapshot = self.system.start()
        t0 = self.decomposition.locate(*self.system.position(start_snapshot))
        z0 = self.graph.start_state(self.labels[t0]) if t0 >= 0 else -1
        if z0 < 0:
            return self._finish(begin, PlanResult(False, 0.0, reason="start-invalid" if t0 < 0 else "start-rejected"))
        start = self.si.allocState()
        self._add_row(start_snapshot, z0, t0, -1, 0, start)
        if z0 in self.graph.accepting:
            return self._finish(begin, self._solution([0]))

        pdef = ob.ProblemDefinition(self.si)
        pdef.addStartState(start)
        goal = _goal_class(ob)(self.si, self)
        pdef.setGoal(goal)
        planner = {"rrt": oc.RRT, "kpiece1": oc.KPIECE1, "est": oc.EST}[name](self.si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        deadline = begin + time_limit
        clock = {"next_report": begin + PROGRESS_PERIOD, "reason": None}

        def stop() -> bool:
            self.stats.iterations += 1
            now = time.perf_counter()
            if now >= deadline:
                clock["reason"] = "timeout"
            elif self.should_stop is not None and self.should_stop():
                clock["reason"] = "stopped"
            elif self.progress is not None and now >= clock["next_report"]:
                clock["next_report"] = now + PROGRESS_PERIOD
                self.progress({"elapsed": now - begin, "tree_size": len(self.z), "lead": [],
                               "distance": self.best_distance})
            return clock["reason"] is not None

        planner.solve(ob.PlannerTerminationCondition(stop))
        self.stats.tree_size = _vertex_count(ob, oc, self.si, planner)
        if not pdef.hasExactSolution():
            return self._finish(begin, PlanResult(False, 0.0, reason=clock["reason"] or "timeout"))
        path = pdef.getSolutionPath()
        rows = [self._row(path.getState(i)) for i in range(path.getStateCount())]
        result = self._solution(rows)
        dim, dt = self.control_dim, self.system.dt
        for i in range(path.getControlCount()):
            control = path.getControl(i)
            result.controls.append(tuple(control[j] for j in range(dim)))
            result.steps.append(round(path.getControlDuration(i) / dt))
        result.durations = [s * dt for s in result.steps]
        return self._finish(begin, result)

    def _solution(self, path_rows: list[int]) -> PlanResult:
        """The states at the path's rows and the trace of every step leading to its last row;
        the caller adds the controls."""
        chain = []
        k = path_rows[-1]
        while k >= 0:
            chain.append(k)
            k = self.parent[k]
        chain.reverse()
        letters = self.decomposition.letters
        trace = [letters[self.labels[self.triangle[chain[0]]]]]
        zs = [self.z[chain[0]]]
        for k in chain[1:]:
            letter = letters[self.labels[self.triangle[k]]]
            if letter != trace[-1]:
                trace.append(letter)
                zs.append(self.z[k])
        return PlanResult(True, 0.0, states=[self.snapshot[k] for k in path_rows], trace=trace,
                          automaton_states=zs, pushes=sum(self.pushed[k] for k in chain))

    def _finish(self, begin: float, result: PlanResult) -> PlanResult:
        result.stats = self.stats
        result.planning_time = time.perf_counter() - begin
        return result


def _vertex_count(ob, oc, si, planner) -> int:
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    return data.numVertices()


def _goal_class(ob):
    class AutomatonGoal(ob.GoalRegion):
        """Satisfied where the automaton accepts; the distance is letters to acceptance."""

        def __init__(self, si, run):
            super().__init__(si)
            self.run = run
            self.setThreshold(0.5)  # OMPL tests distance < threshold; distances are whole

        def distanceGoal(self, state):
            return self.run.distance_to_acceptance(state)

    return AutomatonGoal


def _projection_class(ob):
    class PositionPerAutomatonState(ob.ProjectionEvaluator):
        """(x + z · stride, y): the workspace once per automaton state."""

        def __init__(self, space, run):
            super().__init__(space)
            self.run = run

        def getDimension(self):
            return 2

        def project(self, state, projection):
            k = self.run._row(state)
            z = self.run.z[k] if k >= 0 and self.run.z[k] >= 0 else 0
            projection[0] = state[0][0] + z * self.run.stride
            projection[1] = state[0][1]

    return PositionPerAutomatonState
