"""RHCR (``policy=rhcr``): Rolling-Horizon Collision Resolution (Li et al., AAAI 2021), the
centralized lifelong planner, on :mod:`tokf.expert.rhcr`'s windowed PBS.

Every ``horizon`` steps (h) it plans a window of ``window`` steps (w >= h) for every robot from
where they stand, conflicts resolved only inside the window, and the robots follow that plan
until the next replan. Positions are known at the first ``act`` only, so that is where the first
plan is made.

Between replans, a robot whose goal differs from the one it was planned for (``act``'s
``goals``: in lifelong use a robot that has just arrived) is planned at once, alone, for the
rest of the window, under the other robots' plans (below all of them, as PBS would put a robot
added last); where no such path exists it keeps its plan (it was conflict-free) until the next
replan. RHCR as published knows each robot's whole goal sequence in advance, so its windowed
paths go on to the next goals (POGEMA's RHCR reads ``global_lifelong_targets_xy``). So does this
one where the rollout hands it the task stream (:meth:`RhcrPolicy.know_tasks`: the lifelong
rollouts and the LMAPF suites do): each robot's path goes on to its next ``known_goals`` goals
inside the window, and a robot that arrives keeps its plan. Where the tasks are not known (the
plain ``act(positions, goals)`` API reveals a goal on arrival only), a robot given a new goal
between replans is planned at once, the nearest rule that does not leave an arrived robot
waiting up to h steps; ``plan_new_goals=False`` waits for the next replan instead.

Every joint move is decided by PIBT (:func:`tokf.world.pibt.pibt_case`), so every move is
valid whatever the plan: a planned robot has its planned move as its one candidate (held to
it where it can be, as LaCAM constrains PIBT) and decides before every unplanned robot; a robot
the replan left unplanned (time limit, or PBS found no conflict-free plan) ranks its moves by
BFS distance to its goal, ties at random, as greedy PIBT (:mod:`tokf.rollout.pibt`) does.
Within each group PIBT's own priorities order them (steps off the goal). A conflict-free plan
is executed exactly; where an unplanned robot stands in a planned robot's way and cannot be
pushed aside, the planned robot waits and the next step replans.

NumPy and the standard library only.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import asdict, dataclass

import numpy as np

from tokf.expert.rhcr import WindowedSolver, cell_at, path_from
from tokf.rollout.base import BatchAxisPolicy, case_rngs
from tokf.world.grid import FAR, IDLE, valid_targets
from tokf.world.lifelong import TaskStream
from tokf.world.pibt import initial_priorities, pibt_case, update_priorities

log = logging.getLogger(__name__)

# Added to a planned robot's PIBT priority: above every unplanned robot's (steps off its goal).
PLANNED = float(1 << 40)


@dataclass(frozen=True)
class RhcrConfig:
    """RHCR's settings: the planning window ``window`` (w), the replanning period ``horizon``
    (h, ``1 <= h <= w``), the wall-clock ``time_limit`` in seconds of one replan, whether a
    robot given a new goal between replans is planned at once (``plan_new_goals``), how many of
    each robot's next goals its windowed path goes on to where the tasks are known in advance
    (``known_goals``; 0: it stops at its goal), and the ``seed`` of the random tie-breaks of
    unplanned robots and PIBT's priorities. The defaults are the POGEMA benchmark's RHCR
    (w = 10, h = 5, 10 s, goal sequences known)."""

    window: int = 10
    horizon: int = 5
    time_limit: float = 10.0
    plan_new_goals: bool = True
    known_goals: int = 4
    seed: int = 0

    def __post_init__(self) -> None:
        if not 1 <= self.horizon <= self.window:
            raise ValueError(
                f"rhcr: need 1 <= horizon <= window, got horizon={self.horizon}, "
                f"window={self.window}"
            )
        if not self.time_limit > 0:
            raise ValueError(f"rhcr: time_limit must be > 0, got {self.time_limit}")
        if self.known_goals < 0:
            raise ValueError(f"rhcr: known_goals must be >= 0, got {self.known_goals}")

    def name(self) -> str:
        """``rhcr`` with the benchmark's settings, else ``rhcr`` and the settings changed,
        e.g. ``rhcr-window15``: how results and tables tell the variants apart."""
        default = RhcrConfig()
        changed = [
            f"{key.replace('_', '')}{value:g}"
            for key, value in asdict(self).items()
            if value != getattr(default, key)
        ]
        return "-".join(["rhcr", *changed])


@dataclass
class Replan:
    """One replan of one case (``case``: its place in the batch then): when (``step``), how
    long it took, how it ended, how many robots it planned."""

    case: int
    step: int
    runtime_s: float
    solved: bool
    timed_out: bool
    planned: int
    high_level_nodes: int


class _Case:
    """One case's rolling plan: each robot's path and the step its path starts at."""

    def __init__(self, obstacles: np.ndarray, goals: list[int]) -> None:
        self.solver = WindowedSolver(obstacles)
        self.goals = goals  # the goals the plan is for
        self.paths: list[tuple[int, ...] | None] = []
        self.since: list[int] = []  # the step each path's t = 0 is
        self.origin = 0  # the step of the last replan
        self.replan = True
        self.retargeted: set[int] = set()  # robots given a new goal since the last step

    def at(self, agent: int, step: int) -> int | None:
        path = self.paths[agent]
        return None if path is None else cell_at(path, step - self.since[agent])


class RhcrPolicy(BatchAxisPolicy):
    """Rolling-Horizon Collision Resolution: windowed PBS every ``horizon`` steps, PIBT for the
    robots it could not plan (module docstring). ``replans`` records every replan since
    :meth:`reset`; ``fitted`` counts the robots planned alone for a new goal between replans."""

    def __init__(self, config: RhcrConfig | None = None, name: str = "rhcr") -> None:
        self.config = config or RhcrConfig()
        self.name = name

    def keep(self, cases: np.ndarray) -> bool:
        cases = np.asarray(cases, dtype=np.int64)
        self.obstacles = self.obstacles[cases]
        self._cases = [self._cases[case] for case in cases.tolist()]
        self._rngs = [self._rngs[case] for case in cases.tolist()]
        self.goals, self._arrived = self.goals[cases], self._arrived[cases]
        self._epsilon, self._priorities = self._epsilon[cases], self._priorities[cases]
        self._task_cases = self._task_cases[cases]
        return True

    def know_tasks(self, tasks: TaskStream) -> None:
        """Plan with the robots' task sequences (``tasks``, the stream the rollout advances;
        its cases are this batch's), as RHCR does where the goals are known in advance: call
        it after :meth:`reset`."""
        self._tasks = tasks

    def _reset(self, obstacles: np.ndarray, goals: np.ndarray) -> None:
        self.obstacles, self.goals = np.asarray(obstacles, dtype=bool), goals
        width = self.obstacles.shape[2]
        cells = (goals[..., 0] * width + goals[..., 1]).tolist()
        self._cases = [_Case(self.obstacles[b], cells[b]) for b in range(len(cells))]
        self._rngs = case_rngs(self.config.seed, self.obstacles, goals)
        self._epsilon = initial_priorities(goals.shape[1], self._rngs)
        self._priorities = self._epsilon.copy()
        self._arrived = np.zeros(goals.shape[:2], dtype=bool)  # new goal on the old one
        self._step = 0
        self.replans: list[Replan] = []
        self.fitted = 0
        self._tasks: TaskStream | None = None
        self._task_cases = np.arange(len(cells))  # each case's index in the task stream

    def _retarget(self, positions: np.ndarray, goals: np.ndarray, changed: np.ndarray) -> None:
        # PIBT's clock counts steps since the robot last stood on its goal: one given a new
        # goal where it stands on its old one has just arrived (its priority drops in _act).
        self._arrived |= changed & (positions == self.goals).all(-1)
        self.goals = goals
        width = self.obstacles.shape[2]
        cells = (goals[..., 0] * width + goals[..., 1]).tolist()
        for b in np.flatnonzero(changed.any(1)).tolist():
            case = self._cases[b]
            case.goals = cells[b]
            case.retargeted.update(np.flatnonzero(changed[b]).tolist())

    def _act(self, positions: np.ndarray) -> np.ndarray:
        width = self.obstacles.shape[2]
        here = (positions[..., 0] * width + positions[..., 1]).tolist()
        valid = valid_targets(self.obstacles, positions).tolist()
        on_goal = (positions == self.goals).all(-1) | self._arrived
        self._arrived[:] = False
        self._priorities = update_priorities(self._priorities, self._epsilon, on_goal)
        actions = np.full(positions.shape[:2], IDLE, dtype=np.int64)
        self.overridden = np.zeros(positions.shape[:2], dtype=bool)
        # A push chain can be as long as the team: let the recursion go that deep.
        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, 2 * positions.shape[1] + 100))
        try:
            for b, case in enumerate(self._cases):
                self._update(b, case, here[b])
                actions[b] = self._moves(b, case, here[b], valid[b])
        finally:
            sys.setrecursionlimit(limit)
        self._step += 1
        return actions

    def _moves(self, b: int, case: _Case, here: list[int], valid: list[list[bool]]) -> list[int]:
        """One case's joint move by PIBT: a planned robot has its planned move as its one
        candidate (held to it where it can be, as LaCAM constrains PIBT), an unplanned one
        its valid moves by BFS distance to its goal."""
        width = self.obstacles.shape[2]
        steps = (-width, -1, width, 1, 0)  # the world's actions as flat-cell steps
        candidates, planned = [], []
        for agent, cell in enumerate(here):
            nxt = case.at(agent, self._step + 1)
            if nxt is not None and case.at(agent, self._step) == cell:
                candidates.append([(step_action(cell, nxt, width), nxt)])
                planned.append(True)
            else:
                if nxt is not None:
                    case.replan = True  # off its plan (cannot happen but by a push): replan
                ranking = self._ranking(b, case, agent, cell)
                candidates.append([(a, cell + steps[a]) for a in ranking if valid[agent][a]])
                planned.append(False)
        priorities = self._priorities[b] + PLANNED * np.array(planned)
        order = np.argsort(-priorities, kind="stable").tolist()
        chosen = pibt_case(candidates, here, order)
        for agent, action in enumerate(chosen):
            if action != candidates[agent][0][0]:
                self.overridden[b, agent] = True
                if planned[agent]:
                    case.replan = True  # pushed off its plan: the plan no longer holds
        return chosen

    def _update(self, b: int, case: _Case, here: list[int]) -> None:
        """Replan when due; else fit in the robots whose goal changed (``plan_new_goals``)."""
        config = self.config
        changed, case.retargeted = sorted(case.retargeted), set()
        if case.replan or self._step - case.origin >= config.horizon:
            upcoming = self._upcoming(b)
            plan = case.solver.solve(
                here, case.goals, config.window, config.time_limit, upcoming
            )
            case.paths, case.since = plan.paths, [self._step] * len(here)
            case.origin, case.replan = self._step, False
            self.replans.append(
                Replan(
                    case=b,
                    step=self._step,
                    runtime_s=plan.runtime_s,
                    solved=plan.solved,
                    timed_out=plan.timed_out,
                    planned=sum(plan.planned),
                    high_level_nodes=plan.high_level_nodes,
                )
            )
            if not plan.solved:
                log.debug(
                    "rhcr: case %d step %d: %d of %d robots planned (%s)",
                    b,
                    self._step,
                    sum(plan.planned),
                    len(here),
                    "time limit" if plan.timed_out else "no conflict-free node",
                )
            return
        if not config.plan_new_goals:
            return
        left = case.origin + config.window - self._step  # the rest of the window
        upcoming = None  # the robots' next goals, read once for the first robot that needs them
        for agent in changed:
            path = case.paths[agent]
            if path is not None and case.goals[agent] in path[self._step - case.since[agent] :]:
                continue  # planned with its task sequence: its path goes on to this goal
            reserved = [
                path_from(case.paths[other], self._step - case.since[other])
                for other in range(len(here))
                if other != agent and case.paths[other] is not None
            ]
            if upcoming is None:
                upcoming = self._upcoming(b) or [()] * len(here)
            path = case.solver.plan_one(
                here[agent], case.goals[agent], reserved, left, upcoming[agent]
            )
            if path is not None:
                case.paths[agent], case.since[agent] = path, self._step
                self.fitted += 1

    def _upcoming(self, b: int) -> list[list[int]] | None:
        """Case ``b``'s robots' next ``known_goals`` goals as flat cells, where the tasks are
        known (:meth:`know_tasks`); else None."""
        if self._tasks is None or not self.config.known_goals:
            return None
        goals = self._tasks.upcoming(int(self._task_cases[b]), self.config.known_goals)
        return (goals[..., 0] * self.obstacles.shape[2] + goals[..., 1]).tolist()

    def _ranking(self, b: int, case: _Case, agent: int, cell: int) -> list[int]:
        """The robot's five actions by BFS distance of their cells to its goal, ties at random
        (moves off the map or into obstacles anywhere: the caller drops them)."""
        distances = case.solver.distances(case.goals[agent])
        width = self.obstacles.shape[2]
        keys = (self._rngs[b].random(5) * 0.5).tolist()
        for action, target in enumerate((cell - width, cell - 1, cell + width, cell + 1, cell)):
            # A move off a side edge reads the next row's cell: invalid, the caller drops it.
            distance = distances[target] if 0 <= target < len(distances) else -1
            keys[action] += FAR if distance < 0 else distance
        return sorted(range(5), key=keys.__getitem__)


def step_action(cell: int, nxt: int, width: int) -> int:
    """The world's action (up, left, down, right, idle) from ``cell`` to the adjacent ``nxt``."""
    step = nxt - cell
    if step == 0:
        return IDLE
    return {-width: 0, -1: 1, width: 2, 1: 3}[step]
