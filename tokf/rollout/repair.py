"""Local repair (``Execution.repair_after``): robots that stop coming closer to their goals
plan their next steps with their neighbours.

PIBT (with swap and make way) is incomplete: in one-cell corridors a few robots can go round
the same cells for ever, each move valid, none closer to its goal (in POGEMA's 20x20 mazes at 64
robots, 11 of 128 seed-0 episodes end so whatever the step limit). A search unties such knots
where the greedy rules cannot. Here a robot off its goal whose BFS distance to it has not
reached a new low for ``repair_after`` steps triggers a repair: it and every robot within
:data:`REPAIR_RADIUS` (Manhattan) of it, at most :data:`REPAIR_GROUP` of them nearest first,
are planned together by windowed PBS (:class:`tokf.expert.rhcr.WindowedSolver`, RHCR's solver)
for :data:`REPAIR_WINDOW` steps, the robots outside the group ignored (PIBT resolves what they
meet). Under PIBT a planned robot then ranks its planned move first, and one whose planned move
is a step decides before every unplanned robot; one planned to wait keeps its own priority, so
that a plan never turns a robot into a wall the others cannot push (a robot pushed off its plan
leaves it). A robot leaves its plan at the window's end, off its plan, or given a new goal
(lifelong). No repair starts where a group is still following its plan; the robots of a repair
that PBS could not solve within :data:`REPAIR_TIME_LIMIT` wait ``repair_after`` steps again.

Every joint move stays PIBT's, so every move is valid. A group is a neighbourhood (robots a few
cells apart, inside the communication radius) solving its own small problem, as neighbours
would by exchanging messages: nobody plans for the whole map. Robots on their goals in the
group are planned too (they step aside and come back). Where nobody waits ``repair_after``
steps no move changes. PBS's limit is wall clock: a repair that reaches it depends on the
machine's speed (none did in the runs of docs/findings.md, "Local repair": groups of 2-16
robots plan in milliseconds).
"""

from __future__ import annotations

import numpy as np

from tokf.expert.rhcr import WindowedSolver, cell_at
from tokf.rollout.rhcr import PLANNED, step_action
from tokf.world.grid import IDLE

REPAIR_RADIUS = 4  # Manhattan distance from a triggering robot to the robots it plans with
REPAIR_GROUP = 16  # at most this many robots in one repair (nearest first)
REPAIR_WINDOW = 16  # steps a repair plans and its group follows
REPAIR_TIME_LIMIT = 1.0  # seconds of PBS per repair


class LocalRepair:
    """The repairs of a batch of ``B`` cases of ``N`` robots (module docstring): call
    :meth:`steer` each step before PIBT decides, :meth:`followed` after."""

    def __init__(self, obstacles: np.ndarray, num_agents: int, repair_after: int) -> None:
        self.obstacles = np.asarray(obstacles, dtype=bool)
        self.repair_after = int(repair_after)
        shape = (len(self.obstacles), num_agents)
        self._best = np.full(shape, np.iinfo(np.int64).max, dtype=np.int64)
        self._waiting = np.zeros(shape, dtype=np.int64)  # steps since a new low
        # Per case: robot -> (its planned path, the step its t = 0 is).
        self._plans: list[dict[int, tuple[tuple[int, ...], int]]] = [{} for _ in range(shape[0])]
        self._solvers: list[WindowedSolver | None] = [None] * shape[0]  # made on first use
        self._step = 0
        self.repairs = 0  # repairs planned since the reset (solved ones)
        self.failed = 0  # repairs PBS did not solve in time

    def keep(self, cases: np.ndarray) -> None:
        self.obstacles = self.obstacles[cases]
        self._best, self._waiting = self._best[cases], self._waiting[cases]
        self._plans = [self._plans[case] for case in cases.tolist()]
        self._solvers = [self._solvers[case] for case in cases.tolist()]

    def forget(self, changed: np.ndarray) -> None:
        """Robots given a new goal (``B x N`` bool) leave their plans and start afresh."""
        self._best[changed] = np.iinfo(np.int64).max
        self._waiting[changed] = 0
        for case, agent in zip(*np.nonzero(changed)):
            self._plans[case].pop(int(agent), None)

    def steer(
        self,
        positions: np.ndarray,
        distances: np.ndarray,
        goals: np.ndarray,
        rankings: np.ndarray,
        priorities: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """This step's ``rankings`` (``B x N x 5``) and PIBT ``priorities`` (``B x N``) with
        every planned robot's planned move first and its priority above the others'; plans
        new repairs for robots waiting ``repair_after`` steps (``distances``: each robot's
        BFS distance to its goal now, ``B x N``)."""
        improved = distances < self._best
        self._best = np.minimum(self._best, distances)
        self._waiting = np.where(improved, 0, self._waiting + 1)
        off_goal = (positions != goals).any(-1)
        width = self.obstacles.shape[2]
        cells = positions[..., 0] * width + positions[..., 1]
        rankings, priorities = rankings.copy(), priorities.copy()
        for case in range(len(cells)):
            plans = self._plans[case]
            waiting = off_goal[case] & (self._waiting[case] >= self.repair_after)
            for agent in np.flatnonzero(waiting).tolist():
                if agent not in plans:
                    self._repair(case, agent, cells[case], goals[case])
            for agent, (path, since) in list(plans.items()):
                t = self._step - since
                if t >= REPAIR_WINDOW or cell_at(path, t) != cells[case, agent]:
                    del plans[agent]  # the window is over, or it was pushed off its plan
                    continue
                action = step_action(int(cells[case, agent]), cell_at(path, t + 1), width)
                order = rankings[case, agent]
                rankings[case, agent] = [action, *(a for a in order.tolist() if a != action)]
                if action != IDLE:
                    priorities[case, agent] += PLANNED
        return rankings, priorities

    def followed(self, actions: np.ndarray, rankings: np.ndarray) -> None:
        """After PIBT: a planned robot that did not take its planned move (``rankings``' first,
        as :meth:`steer` returned them) leaves its plan."""
        for case, plans in enumerate(self._plans):
            for agent in [a for a in plans if actions[case, a] != rankings[case, a, 0]]:
                del plans[agent]
        self._step += 1

    def _repair(self, case: int, agent: int, cells: np.ndarray, goals: np.ndarray) -> None:
        """Plan ``agent`` and its neighbours together (module docstring)."""
        width = self.obstacles.shape[2]
        rows, cols = np.divmod(cells, width)
        reach = np.abs(rows - rows[agent]) + np.abs(cols - cols[agent])
        near = np.flatnonzero(reach <= REPAIR_RADIUS)
        group = near[np.argsort(reach[near], kind="stable")][:REPAIR_GROUP].tolist()
        if any(member in self._plans[case] for member in group):
            return  # a repair under way there: one at a time, tried again when it ends
        solver = self._solvers[case]
        if solver is None:  # the map's neighbour lists and goal fields, kept for the episode
            solver = self._solvers[case] = WindowedSolver(self.obstacles[case])
        starts = cells[group].tolist()
        targets = (goals[group, 0] * width + goals[group, 1]).tolist()
        plan = solver.solve(starts, targets, REPAIR_WINDOW, REPAIR_TIME_LIMIT)
        self._waiting[case, group] = 0  # tried: the next attempt waits repair_after again
        if not plan.solved:
            self.failed += 1
            return
        self.repairs += 1
        for member, path in zip(group, plan.paths):
            self._plans[case][member] = (path, self._step)

