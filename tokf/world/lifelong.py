"""Lifelong MAPF: robots that get a new goal on arrival, and throughput (POGEMA 1.4.0's rules).

The world's rule, as POGEMA's ``PogemaLifeLong.step`` with ``on_target='restart'``: after the
joint move of step ``t`` (positions at time ``t + 1``), every robot standing on its current goal
counts one goal reached and gets its next goal at once, the same step; it plans for the new one
from time ``t + 1`` on. A robot is checked once a step, after the move: one that starts on its
goal counts it only if it is still there after the first move, and a new goal on its own cell
counts again one step later. **Throughput** is POGEMA's ``avg_throughput``
(``LifeLongAverageThroughputMetric``): the (step, robot) pairs with the robot on its goal after
the step's move, over the episode, divided by ``max_episode_steps``; since the goal moves away
at once, that is the goals reached per step. There is no success in lifelong mode.

A :class:`TaskStream` gives each robot its goals, one after another, in one of two ways:

- **given sequences** (a scenario, POGEMA's ``targets_xy``): robot ``i`` has ``g_0, g_1, ...``,
  ``g_0`` first, cycled when exhausted, as POGEMA does with custom sequences;
- **round robin** over a pool of task cells (the League of Robot Runners' ``roundrobin``):
  robot ``k`` of ``n`` gets pool line ``(j * n + k) mod m`` as its ``j``-th goal;
- **generated** from a seed: POGEMA's ``generate_new_target``: a uniform free cell of the
  robot's connected component other than its position, drawn from the robot's own stream.
  The streams are POGEMA's own (``default_rng(seed).integers(2**31 - 1, size=N)`` seeds a
  ``default_rng`` per robot; the component's cells in row-major order; draws repeated while
  they hit the robot's cell), so from the same first goals and positions the goals are
  POGEMA's, goal for goal.

Plain NumPy, batched over ``B`` cases of ``N`` robots like the rest of :mod:`tokf.world`.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from tokf.world.grid import _neighbours
from tokf.world.step import _batched


class TaskStream:
    """Every robot's goals, one after another: ``B`` cases x ``N`` robots.

    Make one with :meth:`from_sequences` (given goals, cycled) or :meth:`generated` (seeded).
    :meth:`reset` restarts every stream and gives the first goals; :meth:`update` applies the
    goal-update rule after a joint move. ``goals`` (``B x N x 2``) are the current goals.
    """

    def __init__(
        self,
        first_goals: np.ndarray,
        sequences: list[list[np.ndarray]] | None = None,
        obstacles: np.ndarray | None = None,
        seeds: Sequence[int] | None = None,
        pool: np.ndarray | None = None,
    ) -> None:
        # Use from_sequences, round_robin or generated: exactly one of sequences, pool or
        # (obstacles, seeds).
        self.first_goals = np.asarray(first_goals, dtype=np.int64)
        self.sequences = sequences
        self.pool = pool
        self.obstacles = obstacles
        self.seeds = None if seeds is None else [int(seed) for seed in seeds]
        self._components: list[dict[int, np.ndarray]] = []
        self._labels: list[np.ndarray] = []
        if obstacles is not None:
            self._labels = [component_labels(case) for case in obstacles]
            self._components = [{} for _ in obstacles]
        self.reset()

    @classmethod
    def from_sequences(cls, sequences: Sequence[Sequence[np.ndarray]] | np.ndarray) -> TaskStream:
        """Given goals: ``sequences[b][i]`` is robot ``i`` of case ``b``'s goals (``K x 2``,
        ``K >= 1``, ``(row, col)``), in order, cycled when exhausted (POGEMA's ``targets_xy``).
        A ``B x N x K x 2`` array works too."""
        cases = [
            [np.asarray(goals, dtype=np.int64).reshape(-1, 2) for goals in robots]
            for robots in sequences
        ]
        if not cases or len({len(robots) for robots in cases}) != 1:
            raise ValueError("sequences: one list of goal sequences per case, equally many robots")
        for b, robots in enumerate(cases):
            for i, goals in enumerate(robots):
                if len(goals) == 0:
                    raise ValueError(f"sequences: robot {i} of case {b} has no goal")
        first = np.array([[goals[0] for goals in robots] for robots in cases], dtype=np.int64)
        return cls(first.reshape(len(cases), -1, 2), sequences=cases)

    @classmethod
    def round_robin(cls, pool: np.ndarray, num_agents: int, batch: int = 1) -> TaskStream:
        """Goals dealt round robin from ``pool`` (``M x 2`` cells, in order): robot ``k`` of
        ``num_agents`` gets line ``(j * num_agents + k) mod M`` as its ``j``-th goal, in every
        one of ``batch`` cases (the League of Robot Runners' ``roundrobin`` assignment)."""
        pool = np.asarray(pool, dtype=np.int64).reshape(-1, 2)
        if len(pool) == 0:
            raise ValueError("round_robin: the task pool is empty")
        if num_agents < 1:
            raise ValueError(f"round_robin: {num_agents} robots")
        first = pool[np.arange(num_agents) % len(pool)]
        return cls(np.broadcast_to(first, (batch, num_agents, 2)), pool=pool)

    def task_index(self) -> np.ndarray:
        """``B x N``: the pool line of every robot's current goal (round robin only)."""
        if self.pool is None:
            raise ValueError("task_index: the goals are not dealt from a pool")
        num_agents = self.goals.shape[1]
        return (self._index * num_agents + np.arange(num_agents)) % len(self.pool)

    @classmethod
    def generated(
        cls, obstacles: np.ndarray, first_goals: np.ndarray, seed: int | Sequence[int] = 0
    ) -> TaskStream:
        """Seeded goals after ``first_goals`` (``B x N x 2``): a uniform free cell of the robot's
        connected component other than its position (POGEMA's ``generate_new_target``, from
        POGEMA's per-robot streams of ``seed``; one seed for every case, or one per case)."""
        first_goals = np.asarray(first_goals, dtype=np.int64)
        batch = first_goals.shape[0]
        obstacles = np.array(_batched(obstacles, batch), dtype=bool)
        seeds = [int(seed)] * batch if np.ndim(seed) == 0 else list(seed)
        if len(seeds) != batch:
            raise ValueError(f"generated: {len(seeds)} seeds for {batch} cases")
        return cls(first_goals, obstacles=obstacles, seeds=seeds)

    @property
    def generative(self) -> bool:
        return self.sequences is None and self.pool is None

    def reset(self) -> np.ndarray:
        """Restart every robot's stream; ``B x N x 2``: the first goals (a copy)."""
        self.goals = self.first_goals.copy()
        batch, num_agents = self.goals.shape[:2]
        self._index = np.zeros((batch, num_agents), dtype=np.int64)  # place in its sequence
        if self.generative:
            # POGEMA's PogemaLifeLong._initialize_grid: one stream per robot, from the seed.
            self._rngs = [
                [
                    np.random.default_rng(robot_seed)
                    for robot_seed in np.random.default_rng(seed).integers(
                        np.iinfo(np.int32).max, size=num_agents
                    )
                ]
                for seed in self.seeds
            ]
        return self.goals.copy()

    def update(self, positions: np.ndarray) -> np.ndarray:
        """The goal-update rule after a joint move: ``B x N`` bool, the robots on their goal at
        ``positions`` (``B x N x 2``), each of which counts one goal reached and has its next
        goal in ``goals`` at once."""
        positions = np.asarray(positions, dtype=np.int64)
        arrived = (positions == self.goals).all(-1)
        for case, robot in np.argwhere(arrived).tolist():
            self.goals[case, robot] = self._next(case, robot, positions[case, robot])
        return arrived

    def upcoming(self, case: int, count: int) -> np.ndarray:
        """``N x count x 2``: every robot of ``case``'s next ``count`` goals after its current
        one, the ones :meth:`update` will give it, in order; the stream does not advance. For a
        centralized planner that knows the tasks in advance (RHCR as the POGEMA benchmark runs
        it, reading POGEMA's ``global_lifelong_targets_xy``); a decentralized robot does not."""
        out = np.zeros((self.goals.shape[1], count, 2), dtype=np.int64)
        if self.pool is not None:
            num_agents = self.goals.shape[1]
            later = self._index[case][:, None] + 1 + np.arange(count)
            return self.pool[(later * num_agents + np.arange(num_agents)[:, None]) % len(self.pool)]
        for robot in range(self.goals.shape[1]):
            if not self.generative:
                goals = self.sequences[case][robot]
                index = self._index[case, robot] + 1 + np.arange(count)
                out[robot] = goals[index % len(goals)]
                continue
            # A robot's next goal is drawn where it arrives, on its goal: replay its own
            # stream's draws on a copy, goal after goal.
            rng, here = self._rngs[case][robot], self.goals[case, robot]
            self._rngs[case][robot] = copy.deepcopy(rng)
            for k in range(count):
                here = out[robot, k] = self._next(case, robot, here)
            self._rngs[case][robot] = rng
        return out

    def _next(self, case: int, robot: int, position: np.ndarray) -> np.ndarray:
        if self.pool is not None:
            self._index[case, robot] += 1
            line = (self._index[case, robot] * self.goals.shape[1] + robot) % len(self.pool)
            return self.pool[line]
        if not self.generative:
            goals = self.sequences[case][robot]
            self._index[case, robot] = (self._index[case, robot] + 1) % len(goals)
            return goals[self._index[case, robot]]
        cells = self._component(case, position)
        here = int(position[0]) * self.obstacles.shape[2] + int(position[1])
        if len(cells) < 2:
            raise ValueError(
                f"case {case}, robot {robot}: its component is the one cell {position.tolist()}, "
                "no other goal to give it"
            )
        rng = self._rngs[case][robot]
        while True:  # POGEMA's loop: draw again while the draw is the robot's own cell
            cell = int(cells[rng.integers(len(cells))])
            if cell != here:
                return np.array(divmod(cell, self.obstacles.shape[2]), dtype=np.int64)

    def _component(self, case: int, position: np.ndarray) -> np.ndarray:
        """The flat cells of the component holding ``position``, row-major (POGEMA's order)."""
        label = int(self._labels[case][position[0], position[1]])
        cells = self._components[case].get(label)
        if cells is None:
            cells = np.flatnonzero(self._labels[case].ravel() == label)
            self._components[case][label] = cells
        return cells


def component_labels(obstacles: np.ndarray) -> np.ndarray:
    """``H x W`` int32: the 4-connected component of every free cell (0, 1, ... in the order
    their first cells come, row-major), ``-1`` for blocked cells."""
    obstacles = np.asarray(obstacles, dtype=bool)
    height, width = obstacles.shape
    blocked = obstacles.ravel().tolist()
    label = [-1] * (height * width)
    current = 0
    for start in range(height * width):
        if blocked[start] or label[start] >= 0:
            continue
        label[start] = current
        stack = [start]
        while stack:
            cell = stack.pop()
            for other in _neighbours(cell, height, width):
                if label[other] < 0 and not blocked[other]:
                    label[other] = current
                    stack.append(other)
        current += 1
    return np.array(label, dtype=np.int32).reshape(height, width)


def replay_tasks(tasks: TaskStream, trajectory: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The goal-update rule along a recorded trajectory (``T+1 x B x N x 2``, time 0 first):
    ``(goals, arrived)``, every robot's goal at every time (``T+1 x B x N x 2``) and who
    arrived after each step's move (``T x B x N``). Restarts ``tasks``."""
    trajectory = np.asarray(trajectory, dtype=np.int64)
    goals = [tasks.reset()]
    arrived = []
    for positions in trajectory[1:]:
        arrived.append(tasks.update(positions))
        goals.append(tasks.goals.copy())
    shape = trajectory.shape[1:3]
    return np.stack(goals), np.stack(arrived) if arrived else np.zeros((0, *shape), dtype=bool)


def goal_timeline(given: Sequence[np.ndarray], steps: int) -> np.ndarray:
    """``T x N x 2``: every robot's goal at every time ``0 .. steps - 1`` from the goals it was
    given (``given[i]``: ``K x 3`` rows ``(t, row, col)``, the time each goal was handed out,
    as a lifelong rollout records them; the first at ``t = 0``)."""
    timeline = np.zeros((steps, len(given), 2), dtype=np.int64)
    for robot, rows in enumerate(given):
        for t, row, col in np.asarray(rows, dtype=np.int64).reshape(-1, 3).tolist():
            timeline[min(t, steps) :, robot] = (row, col)
    return timeline


def throughput(goals_reached: np.ndarray, max_episode_steps: int) -> np.ndarray:
    """POGEMA's ``avg_throughput`` of each case: its goals reached (``B x N``, per robot; or
    ``N`` for one case) summed over robots, over ``max_episode_steps``."""
    return np.asarray(goals_reached).sum(-1) / max_episode_steps
