"""LaCAM (Okumura, AAAI 2023): the expert for instances too large for CBS (hundreds to thousands
of agents), complete but not optimal.

A depth-first search over joint configurations. Each high-level node is one configuration;
its successors come from PIBT (:func:`tokf.world.pibt.pibt_case`, agents preferring the move
that shortens their BFS distance to their goal) run under *constraints*, which a lazily grown
low-level tree supplies: the k-th constraint of a node fixes the next cell of the k-th agent
in the node's priority order, every choice of that cell in turn. The first successor of a
node is plain PIBT (no constraint), so on easy instances LaCAM is PIBT with the bookkeeping of
a search; when PIBT cycles through configurations already seen, the constraints steer it out,
and since every node eventually tries every joint move, the search finds a solution whenever
one exists (given time).

Priorities follow Okumura et al.'s code: initially each agent's distance to its goal over
``N``; at each new configuration +1 for an agent off its goal, reset to the fractional part on
it; agents decide in decreasing priority. Moves are tried in increasing distance to the goal,
ties in a random order from ``seed``: the search is deterministic for a given seed.

The plan is a sequence of configurations, so it is valid by construction (PIBT never makes a
vertex conflict or a swap). Its cost is not bounded: :mod:`tokf.bench.expert` compares it with
CBS's optimum on instances both solve.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from tokf.expert.solution import Solution, SolverError, SolverTimeout
from tokf.world.fields import GoalFields
from tokf.world.grid import ACTIONS, FAR, distance_fields
from tokf.world.instance import Instance
from tokf.world.pibt import SwapGuide, pibt_case


@dataclass
class _Constraint:
    """A low-level node: the next cells of the first ``len(who)`` agents of the order."""

    who: tuple[int, ...] = ()
    where: tuple[int, ...] = ()


@dataclass
class _Node:
    """A high-level node: one joint configuration, reached from ``parent`` in one step."""

    cells: np.ndarray  # N flat cells r * W + c
    parent: _Node | None
    priorities: np.ndarray
    order: np.ndarray  # the agents, decreasing priority
    # Each agent's actions, best first, the first ``moves[i]`` of them valid: a node holds its
    # candidates as N x 5 bytes, and LaCAM._candidates makes the lists when they are read
    # (held as lists of tuples they were some 500 bytes an agent, 90% of the search's memory).
    ranking: np.ndarray  # N x 5 int8
    moves: np.ndarray  # N int8
    tree: deque = field(default_factory=lambda: deque([_Constraint()]))


@dataclass(eq=False)
class _TableSwapGuide(SwapGuide):
    """The swap rule reading LaCAM's padded table (``N x (H + 2) x (W + 2)``), so that each goal
    is searched once: its :class:`GoalFields` only gives the goals and is never read. Where
    the goal cannot be reached the table reads ``FAR``, not the store's sentinel; the rule only
    compares distances (and tests for 0), so its choices are the same."""

    table: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        num_agents, rows, cols = self.table.shape
        cells = np.arange(len(self.free))
        # A map cell's flat index in its padded field, and each agent's field in the table.
        self._padded = ((cells // self.width + 1) * cols + cells % self.width + 1).tolist()
        self._base = (np.arange(num_agents) * rows * cols).tolist()
        # ndarray.item on the flat table: the rule's lookups are scalar, and this is the
        # fastest scalar read NumPy has.
        self._distance = self.table.reshape(-1).item

    def to_goal(self, agent: int, cell: int) -> int:
        """The agent's distance to its goal from ``cell`` (a map cell; ``FAR`` where the goal
        cannot be reached)."""
        return self._distance(self._base[agent] + self._padded[cell])


class LaCAM:
    """One LaCAM search over ``instance``; :meth:`run` returns the configurations start..goal."""

    def __init__(self, instance: Instance, seed: int = 0, swap: bool = False) -> None:
        obstacles = instance.grid.obstacles
        self.height, self.width = obstacles.shape
        self.num_agents = instance.num_agents
        self.rng = np.random.default_rng(seed)
        # One padded BFS field per agent: the five moves of any cell are plain lookups. Searched
        # by one BFS of every goal over the map, not read cell by cell from a GoalFields store:
        # its reads of N x cells hold several int64 copies of that size at once (5.9 GB at
        # 1,000 agents on 200 x 200, against this table's 160 MB).
        self.distance = distance_fields(obstacles[None], instance.goals[None], pad=1, far=FAR)[0]
        starts = np.asarray(instance.starts, dtype=np.int64)
        goals = np.asarray(instance.goals, dtype=np.int64)
        agents = np.arange(self.num_agents)
        start_distance = self.distance[agents, starts[:, 0] + 1, starts[:, 1] + 1]
        unreachable = np.flatnonzero(start_distance >= FAR)
        if unreachable.size:
            raise SolverError(f"lacam: agent {int(unreachable[0])} cannot reach its goal")
        self.lower_bound = int(start_distance.sum())
        self.starts = starts[:, 0] * self.width + starts[:, 1]
        self.goals = goals[:, 0] * self.width + goals[:, 1]
        self.offsets = ACTIONS[:, 0] * self.width + ACTIONS[:, 1]  # each action's flat step
        self.swap = None
        if swap:  # PIBT with swap as the configuration generator (LaCAM2's)
            fields = GoalFields(obstacles[None], instance.goals[None])  # the goals, no search
            self.swap = _TableSwapGuide(
                (~obstacles).ravel().tolist(), fields, 0, table=self.distance
            )
        self.expanded = 0  # high-level nodes created
        self.generated = 0  # configuration generator calls

    def _node(self, cells: np.ndarray, parent: _Node | None) -> _Node:
        on_goal = cells == self.goals
        if parent is None:
            rows, cols = cells // self.width, cells % self.width
            agents = np.arange(self.num_agents)
            priorities = self.distance[agents, rows + 1, cols + 1] / max(self.num_agents, 1)
        else:
            previous = parent.priorities
            priorities = np.where(on_goal, previous - np.floor(previous), previous + 1.0)
        order = np.argsort(-priorities, kind="stable").astype(np.int32)
        self.expanded += 1
        rows, cols = cells // self.width, cells % self.width
        target_rows = rows[:, None] + ACTIONS[:, 0]
        target_cols = cols[:, None] + ACTIONS[:, 1]
        agents = np.arange(self.num_agents)[:, None]
        distance = self.distance[agents, target_rows + 1, target_cols + 1]
        # Ties in a random order (< 1 apart, so distances still decide first); invalid moves
        # (FAR) rank after every valid one.
        keys = distance + 0.5 * self.rng.random(distance.shape)
        ranking = np.argsort(keys, axis=1, kind="stable").astype(np.int8)
        moves = (distance < FAR).sum(1).astype(np.int8)
        return _Node(cells, parent, priorities, order, ranking, moves)

    def _candidates(self, node: _Node) -> list[list[tuple[int, int]]]:
        """Each agent's valid (action, cell) pairs at ``node``, best first."""
        target = (node.cells[:, None] + self.offsets[node.ranking]).tolist()
        return [
            list(zip(actions[:count], targets[:count]))
            for actions, targets, count in zip(node.ranking.tolist(), target, node.moves.tolist())
        ]

    def _successor(self, node: _Node, constraint: _Constraint) -> np.ndarray | None:
        """PIBT from ``node`` with the constrained agents held to their cells (None: it can't)."""
        candidates = self._candidates(node)
        order = node.order.tolist()
        if constraint.who:
            for agent, cell in zip(constraint.who, constraint.where):
                candidates[agent] = [pair for pair in candidates[agent] if pair[1] == cell]
            fixed = set(constraint.who)
            order = list(constraint.who) + [a for a in order if a not in fixed]
        self.generated += 1
        actions = pibt_case(candidates, node.cells.tolist(), order, swap=self.swap)
        for agent in constraint.who:
            if candidates[agent][0][0] != actions[agent]:
                return None
        moves = ACTIONS[np.asarray(actions, dtype=np.int64)]
        return node.cells + moves[:, 0] * self.width + moves[:, 1]

    def _grow(self, node: _Node, constraint: _Constraint) -> None:
        """Low-level expansion: the next agent of the order, at each of its cells in turn."""
        depth = len(constraint.who)
        if depth == self.num_agents:
            return
        agent = int(node.order[depth])
        actions = node.ranking[agent, : node.moves[agent]]
        cells = (node.cells[agent] + self.offsets[actions]).tolist()
        for index in self.rng.permutation(len(cells)).tolist():
            node.tree.append(
                _Constraint(constraint.who + (agent,), constraint.where + (cells[index],))
            )

    def run(self, deadline: float = math.inf, node_limit: int | None = None) -> np.ndarray:
        """``T+1 x N`` flat cells from the starts to the goals."""
        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, 2 * self.num_agents + 100))
        try:
            return self._search(deadline, node_limit)
        finally:
            sys.setrecursionlimit(limit)

    def _search(self, deadline: float, node_limit: int | None) -> np.ndarray:
        root = self._node(self.starts, None)
        explored = {root.cells.tobytes(): root}
        stack = [root]
        while stack:
            if time.perf_counter() > deadline or (node_limit and self.expanded >= node_limit):
                raise SolverTimeout(
                    f"lacam: unsolved within the budget ({self.expanded} configurations, "
                    f"{self.generated} PIBT calls)"
                )
            node = stack[-1]
            if np.array_equal(node.cells, self.goals):
                return self._backtrack(node)
            if not node.tree:
                stack.pop()
                continue
            constraint = node.tree.popleft()
            self._grow(node, constraint)
            cells = self._successor(node, constraint)
            if cells is None:
                continue
            key = cells.tobytes()
            known = explored.get(key)
            if known is not None:
                stack.append(known)  # revisit: its remaining constraints lead elsewhere
                continue
            child = self._node(cells, node)
            explored[key] = child
            stack.append(child)
        raise SolverError("lacam: the instance has no solution")

    @staticmethod
    def _backtrack(node: _Node) -> np.ndarray:
        configurations = []
        while node is not None:
            configurations.append(node.cells)
            node = node.parent
        return np.stack(configurations[::-1])


def solve_lacam(
    instance: Instance,
    time_limit: float | None = 30.0,
    node_limit: int | None = None,
    seed: int = 0,
    swap: bool = False,
) -> Solution:
    """Plan with LaCAM; raises :class:`SolverTimeout` past ``time_limit`` s or ``node_limit``
    configurations, :class:`SolverError` when the instance has no solution. ``swap``: PIBT
    with swap generates the configurations (:class:`tokf.world.pibt.SwapGuide`)."""
    started = time.perf_counter()
    deadline = math.inf if time_limit is None else started + float(time_limit)
    search = LaCAM(instance, seed=seed, swap=swap)
    plan = search.run(deadline, node_limit)  # T+1 x N flat cells
    width = search.width
    on_goal = plan == search.goals
    # Each agent's cost: the step after which it stays on its goal (trailing waits trimmed).
    off_goal = ~on_goal
    last_off = np.where(off_goal.any(0), len(plan) - 1 - np.argmax(off_goal[::-1], axis=0), -1)
    costs = last_off + 1
    paths = [
        np.stack([plan[: cost + 1, agent] // width, plan[: cost + 1, agent] % width], axis=1)
        for agent, cost in enumerate(costs.tolist())
    ]
    return Solution(
        paths=paths,
        sum_of_costs=int(costs.sum()),
        makespan=int(costs.max(initial=0)),
        solver="lacam",
        optimal=False,
        suboptimality_bound=math.inf,
        lower_bound=search.lower_bound,
        runtime_s=time.perf_counter() - started,
        high_level_nodes=search.expanded,
        low_level_expansions=search.generated,
        stats={"configurations": search.expanded, "pibt_calls": search.generated},
    )


__all__ = ["LaCAM", "solve_lacam"]
