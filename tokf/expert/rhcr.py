"""RHCR's windowed solver (Li et al., AAAI 2021): windowed PBS over space-time A*.

Windowed MAPF: a path for every robot such that no two conflict (vertex, swap) in the first
``window`` steps; beyond the window each robot's path is its own shortest path to its goal,
the others ignored. The rolling-horizon loop around it (plan ``w`` steps, execute ``h``,
replan) is :mod:`tokf.rollout.rhcr` as a policy (PIBT for the robots a replan leaves unplanned),
and :func:`solve_rolling_horizon` as an expert's whole plan (no fallback: it gives up instead).

Within the window the rules are SPEC §1's with the goal-staying rule cut at the window: a robot
whose path ends stays on its last cell (its goal) until the window ends, so the others keep off
it; from the window on, nobody reserves anything. A robot whose next goals are known (lifelong
tasks known in advance, ``upcoming``; as RHCR plans with each robot's goal sequence) does not
stop at its goal: its path goes on to the next goals, one leg after another, until it leaves
the window, and only its last goal holds it. A path's cost is its last arrival at the goal
(``len(path) - 1``): inside the window that is the usual MAPF cost, and when a robot cannot
settle within the window it is the window's end plus its BFS distance from where the window
leaves it.

The high level is priority-based search (PBS, Ma et al., AAAI 2019), the solver of the POGEMA
benchmark's RHCR (there over SIPP, here over space-time A*): a depth-first search over partial
priority orders. Its root plans each robot alone (ties broken by fewer
conflicts with the robots planned before); at a conflict between ``a`` and ``b`` it branches
on ``a`` before ``b`` versus ``b`` before ``a``, replans the lower robot and, in topological
order, every robot below it that now conflicts with one above, each against the paths of all
the robots above it (hard reservations inside the window); the cheaper child goes first. The
low level is :func:`tokf.expert.astar.space_time_astar`: a robot's reservations become its
constraint table (vertex and edge constraints up to the window), the others' windowed paths its
conflict-avoidance table. PBS is incomplete: when the time runs out, or the search has no node
left, the plan keeps a conflict-free part, chosen greedily in priority order
(:meth:`WindowedSolver.solve`), and marks the other robots unplanned. A robot whose goal is
unreachable is planned to wait where it is.

Cells are flat ids (``row * width + col``) as in :mod:`tokf.expert.astar`. Goals need not be
distinct (lifelong goals are drawn independently). NumPy and the standard library only.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tokf.expert.astar import ConflictTable, ConstraintTable, SearchSpace, space_time_astar
from tokf.expert.solution import Solution, SolverError, SolverTimeout
from tokf.world.grid import ACTIONS, distance_field
from tokf.world.instance import Instance

Path = tuple[int, ...]


class _Timeout(Exception):
    """The replan's time limit passed."""


@dataclass
class WindowedPlan:
    """The windowed plan of one replan.

    ``paths[i]``: robot ``i``'s cells from ``t = 0`` (its start) to its goal, or ``None`` where it
    is unplanned; after its path ends a robot stays on its last cell. The planned robots'
    paths have no vertex or swap conflict among themselves at times ``1 .. window``.
    ``solved``: every robot planned by the search. ``timed_out``: the time limit stopped it.
    """

    paths: list[Path | None]
    window: int
    solved: bool
    timed_out: bool
    high_level_nodes: int
    low_level_calls: int
    runtime_s: float

    @property
    def planned(self) -> list[bool]:
        return [path is not None for path in self.paths]

    @property
    def sum_of_costs(self) -> int:
        """Sum over the planned robots of ``len(path) - 1`` (each one's last arrival)."""
        return sum(len(path) - 1 for path in self.paths if path is not None)


@dataclass
class _Node:
    """A PBS node: every robot's path and, per robot, the set of robots above it (closed under
    transitivity, so a robot's set holds every robot above any robot above it)."""

    paths: list[Path]
    higher: list[frozenset[int]]
    cost: int
    conflicts: list[tuple[int, int, int]]


def cell_at(path: Path, t: int) -> int:
    """Where a robot following ``path`` stands at time ``t`` (on its last cell after the end)."""
    return path[t] if t < len(path) else path[-1]


def path_from(path: Path, t: int) -> Path:
    """``path`` seen from time ``t`` on (``t`` its new ``0``): its last cell alone after the end."""
    return path[t:] or path[-1:]


def window_conflicts(paths: Sequence[Path], window: int) -> list[tuple[int, int, int]]:
    """Every vertex and swap conflict among ``paths`` at times ``1 .. window``, as
    ``(t, a, b)`` with ``a < b``, earliest first (a robot stays on its last cell)."""
    out: list[tuple[int, int, int]] = []
    before = [path[0] for path in paths]
    for t in range(1, window + 1):
        now = [cell_at(path, t) for path in paths]
        holder: dict[int, int] = {}
        moves: dict[tuple[int, int], int] = {}
        for agent, cell in enumerate(now):
            other = holder.get(cell)
            if other is None:
                holder[cell] = agent
            else:
                out.append((t, other, agent))
            if cell != before[agent]:
                other = moves.get((cell, before[agent]))
                if other is not None:
                    out.append((t, other, agent))
                moves[(before[agent], cell)] = agent
        before = now
    return out


def _conflict(first: Path, second: Path, window: int) -> bool:
    """Whether two paths meet (vertex or swap) at a time in ``1 .. window``."""
    for t in range(1, window + 1):
        u, v = cell_at(first, t), cell_at(second, t)
        if u == v or (u == cell_at(second, t - 1) and v == cell_at(first, t - 1)):
            return True
    return False


class _Space(SearchSpace):
    """The solver's map with one replan's robots, as :func:`space_time_astar` reads it."""

    def __init__(
        self,
        solver: WindowedSolver,
        starts: list[int],
        goals: list[int],
        upcoming: Sequence[Sequence[int]] | None = None,
    ) -> None:
        # The map's parts are the solver's (compiled once per map); the robots are this
        # replan's, so SearchSpace's own constructor (an Instance's, distinct goals) is skipped.
        self.height, self.width = solver.height, solver.width
        self.num_cells = solver.num_cells
        self.neighbours = solver.neighbours
        self.starts, self.goals = starts, goals
        self.heuristics = [solver.distances(goal) for goal in goals]
        self.num_agents = len(starts)
        # Each robot's goals after its goal, in order (none: it stops at its goal).
        self.upcoming = [tuple(int(cell) for cell in cells) for cells in upcoming or []]


class WindowedSolver:
    """Windowed PBS on one map (``H x W`` bool, True blocked).

    Keeps the map's neighbour lists and the BFS distance field of every goal it is asked about
    (the low level's heuristic, and what a robot's path beyond the window follows);
    :meth:`solve` drops the fields of goals no robot has any more.
    """

    def __init__(self, obstacles: np.ndarray) -> None:
        self.obstacles = np.asarray(obstacles, dtype=bool)
        self.height, self.width = self.obstacles.shape
        self.num_cells = self.height * self.width
        blocked = self.obstacles.ravel().tolist()
        neighbours: list[tuple[int, ...]] = []
        for cell in range(self.num_cells):
            row, col = divmod(cell, self.width)
            out = []
            if not blocked[cell]:
                # The world's action order (up, left, down, right), then wait, as SearchSpace.
                for dr, dc in ACTIONS[:4].tolist():
                    r, c = row + dr, col + dc
                    inside = 0 <= r < self.height and 0 <= c < self.width
                    if inside and not blocked[r * self.width + c]:
                        out.append(r * self.width + c)
                out.append(cell)
            neighbours.append(tuple(out))
        self.neighbours = neighbours
        self._fields: dict[int, list[int]] = {}
        self.low_level_calls = 0

    def cells(self, positions: np.ndarray) -> list[int]:
        """``N x 2`` ``(row, col)`` as flat cell ids."""
        positions = np.asarray(positions, dtype=np.int64).reshape(-1, 2)
        return (positions[:, 0] * self.width + positions[:, 1]).tolist()

    def distances(self, goal: int) -> list[int]:
        """BFS distance of every cell to ``goal`` (flat; ``-1`` blocked or unreachable)."""
        field = self._fields.get(goal)
        if field is None:
            field = distance_field(self.obstacles, divmod(goal, self.width)).ravel().tolist()
            self._fields[goal] = field
        return field

    def solve(
        self,
        starts: Sequence[int],
        goals: Sequence[int],
        window: int,
        time_limit: float,
        upcoming: Sequence[Sequence[int]] | None = None,
    ) -> WindowedPlan:
        """A windowed plan for robots at ``starts`` (distinct cells) towards ``goals``, within
        ``time_limit`` seconds of wall clock; ``upcoming[i]``, where given, robot ``i``'s goals
        after its goal (its path goes on to them inside the window: module docstring).

        When PBS finds no conflict-free node in time (or runs out of nodes), the plan keeps,
        from the node with the fewest conflicts, the robots in priority order whose paths meet
        none of those kept before; with time left, each robot left out is replanned alone
        against the kept ones' reservations and kept if that succeeds. The others are
        unplanned (``None``).
        """
        started = time.perf_counter()
        deadline = started + time_limit
        starts, goals = [int(cell) for cell in starts], [int(cell) for cell in goals]
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        wanted = set(goals).union(*(upcoming or []))
        self._fields = {goal: self._fields[goal] for goal in wanted if goal in self._fields}
        space = _Space(self, starts, goals, upcoming)
        calls = self.low_level_calls
        nodes = 0
        node: _Node | None = None
        paths: list[Path | None] = [None] * len(starts)
        timed_out = False
        try:
            node = self._root(space, window, deadline, paths)
            best = node
            stack = [node]
            while stack:
                if time.perf_counter() > deadline:
                    raise _Timeout
                node = stack.pop()
                nodes += 1
                if not node.conflicts:
                    return WindowedPlan(
                        list(node.paths),
                        window,
                        solved=True,
                        timed_out=False,
                        high_level_nodes=nodes,
                        low_level_calls=self.low_level_calls - calls,
                        runtime_s=time.perf_counter() - started,
                    )
                if len(node.conflicts) < len(best.conflicts):
                    best = node
                _, a, b = node.conflicts[0]
                children = []
                for high, low in ((a, b), (b, a)):
                    if low not in node.higher[high]:  # else the order would have a cycle
                        child = self._branch(space, node, high, low, window, deadline)
                        if child is not None:
                            children.append(child)
                # Depth first, the cheaper child next.
                stack.extend(sorted(children, key=lambda child: child.cost, reverse=True))
            node = best
        except _Timeout:
            timed_out = True
            if node is not None:
                node = best
        kept = self._conflict_free(space, node, paths, window, None if timed_out else deadline)
        return WindowedPlan(
            kept,
            window,
            solved=False,
            timed_out=timed_out,
            high_level_nodes=nodes,
            low_level_calls=self.low_level_calls - calls,
            runtime_s=time.perf_counter() - started,
        )

    def plan_one(
        self,
        start: int,
        goal: int,
        reserved: Sequence[Path],
        window: int,
        upcoming: Sequence[int] = (),
    ) -> Path | None:
        """A path from ``start`` to ``goal`` (and on to the ``upcoming`` goals) that meets
        none of the ``reserved`` paths (each from ``t = 0``, now) at times ``1 .. window``;
        ``None`` if there is none. How a robot given a new goal between replans is fitted in
        under the others' plans."""
        space = _Space(self, [int(start)], [int(goal)], [upcoming])
        return self._low(space, 0, list(reserved), [], window)

    # -- PBS ---------------------------------------------------------------------------------

    def _root(self, space: _Space, window: int, deadline: float, paths: list[Path | None]) -> _Node:
        """Every robot alone, in index order, preferring fewer conflicts with those before.
        ``paths`` is filled as it goes, so a time-out leaves the part already planned."""
        for agent in range(space.num_agents):
            if time.perf_counter() > deadline:
                raise _Timeout
            planned = [path for path in paths if path is not None]
            path = self._low(space, agent, [], planned, window)
            # An unreachable goal: the robot waits where it is (its only plan).
            paths[agent] = path if path is not None else (space.starts[agent],)
        full = [path for path in paths if path is not None]
        empty = frozenset()
        return _Node(full, [empty] * len(full), _cost(full), window_conflicts(full, window))

    def _branch(
        self, space: _Space, node: _Node, high: int, low: int, window: int, deadline: float
    ) -> _Node | None:
        """The child of ``node`` with ``high`` above ``low``, or None where a robot it must
        replan has no path under its reservations."""
        higher = list(node.higher)
        above = higher[high] | {high}
        lowered = [agent for agent in range(len(higher)) if agent == low or low in higher[agent]]
        for agent in lowered:
            higher[agent] = higher[agent] | above
        paths = list(node.paths)
        # In a transitively closed order a robot has more robots above it than any robot
        # above it: sorting by that count is a topological order.
        for agent in sorted(lowered, key=lambda agent: len(higher[agent])):
            if agent != low and not any(
                _conflict(paths[agent], paths[other], window) for other in higher[agent]
            ):
                continue
            if time.perf_counter() > deadline:
                raise _Timeout
            reserved = [paths[other] for other in higher[agent]]
            others = [
                paths[other]
                for other in range(len(paths))
                if other != agent and other not in higher[agent]
            ]
            path = self._low(space, agent, reserved, others, window)
            if path is None:
                return None
            paths[agent] = path
        return _Node(paths, higher, _cost(paths), window_conflicts(paths, window))

    def _conflict_free(
        self,
        space: _Space,
        node: _Node | None,
        partial: list[Path | None],
        window: int,
        deadline: float | None,
    ) -> list[Path | None]:
        """The largest conflict-free part of ``node`` (or of the root's ``partial`` paths)
        kept greedily in priority order; with a ``deadline`` still ahead, robots left out are
        fitted in one by one under the kept robots' reservations."""
        paths = node.paths if node is not None else partial
        ranks = node.higher if node is not None else [frozenset()] * len(paths)
        kept: list[Path | None] = [None] * len(paths)
        order = sorted(range(len(paths)), key=lambda agent: len(ranks[agent]))
        for agent in order:
            path = paths[agent]
            if path is not None and not any(
                other is not None and _conflict(path, other, window) for other in kept
            ):
                kept[agent] = path
        for agent in order:
            if kept[agent] is not None:
                continue
            if deadline is None or time.perf_counter() > deadline:
                break
            reserved = [path for path in kept if path is not None]
            kept[agent] = self._low(space, agent, reserved, [], window)
        return kept

    def _low(
        self,
        space: _Space,
        agent: int,
        reserved: list[Path],
        others: list[Path],
        window: int,
    ) -> Path | None:
        """Space-time A* for ``agent``: ``reserved`` are hard (constraints up to ``window``),
        ``others`` soft (fewer conflicts with them break ties among equal costs). With upcoming
        goals, its goals up to the first that the robot alone could not reach within the window,
        one leg after another (each the shortest from where the last one arrived): the number of
        legs is fixed before the search, so that the path's cost (its arrival at the last) is
        comparable across PBS's nodes; where a later leg finds no path, the robot stops at its
        goal."""
        self.low_level_calls += 1
        start, goal = space.starts[agent], space.goals[agent]
        chain = [goal]
        alone = space.heuristics[agent][start]  # its arrival at chain[-1], the others ignored
        for cell in space.upcoming[agent] if space.upcoming else ():
            if alone < 0 or alone >= window:
                break
            step = self.distances(cell)[chain[-1]]
            if step < 0:
                break
            alone += step
            chain.append(cell)
        path = (start,)
        for index, leg_goal in enumerate(chain):
            t0 = len(path) - 1
            final = index == len(chain) - 1
            leg = self._leg(
                path[-1],
                leg_goal,
                [path_from(other, t0) for other in reserved],
                [path_from(other, t0) for other in others],
                max(window - t0, 0),
                settle=final,
            )
            if leg is None:
                break
            path = path + leg[1:]
            if final:
                return path
        if len(chain) == 1:
            return None
        # A leg found no path: the robot stops at its (first) goal after all.
        return self._leg(start, goal, reserved, others, window, settle=True)

    def _leg(
        self,
        start: int,
        goal: int,
        reserved: list[Path],
        others: list[Path],
        window: int,
        settle: bool,
    ) -> Path | None:
        """One leg of :meth:`_low` from ``start`` (now, ``t = 0``) to ``goal``; ``settle``: the
        robot stays on ``goal`` after it (it arrives for good only once the reserved paths have
        left the cell), else it only passes through."""
        space = _Space(self, [start], [goal])
        if space.heuristics[0][start] < 0:
            return None
        n = self.num_cells
        table = ConstraintTable(None, goal, n)
        for path in reserved:
            last = len(path) - 1
            for t in range(1, window + 1):
                cell = path[t] if t <= last else path[last]
                table.vertex.add(t * n + cell)
                if settle and cell == goal and t + 1 > table.min_end:
                    table.min_end = t + 1  # it may settle on its goal only after the others
                if t <= last and path[t - 1] != cell:
                    table.edge.add((t * n + cell) * n + path[t - 1])  # no swap with it
        if reserved:
            table.t_last = max(window, table.min_end)
        cat = ConflictTable([], [], n)
        for path in others:
            last = len(path) - 1
            for t in range(window + 1):
                key = t * n + (path[t] if t <= last else path[last])
                cat.vertex[key] = cat.vertex.get(key, 0) + 1
                if 0 < t <= last and path[t - 1] != path[t]:
                    key = (t * n + path[t - 1]) * n + path[t]
                    cat.edge[key] = cat.edge.get(key, 0) + 1
        cat.horizon = window + 1
        return space_time_astar(space, 0, table, cat).path


def _cost(paths: Sequence[Path]) -> int:
    return sum(len(path) - 1 for path in paths)


def solve_rolling_horizon(
    instance: Instance,
    window: int = 10,
    horizon: int = 5,
    time_limit: float | None = 30.0,
    max_steps: int | None = None,
) -> Solution:
    """RHCR's one-shot plan as an expert's (``solver="rhcr"``): windowed PBS for every robot
    from where they stand, ``horizon`` steps of it executed, replanned, until every robot
    stands on its goal at once.

    Each executed stretch is conflict-free (PBS resolves the first ``window >= horizon`` steps),
    so the whole is a plan under SPEC §1's rules; its cost is what RHCR executes, not an optimum
    (``optimal=False``, no bound; ``lower_bound`` is the sum of shortest-path lengths). It is
    the planner that measured 1.10 x that bound at 150 robots on 32x32 where LaCAM's plans are
    1.48 x. Raises :class:`SolverTimeout` when a replan's PBS finds no conflict-free window (the
    rollout's RHCR would hand those robots to PIBT; a label set wants whole plans), when
    ``time_limit`` seconds pass, or after ``max_steps`` steps (default ``4 (H + W)``: RHCR can
    livelock where robots wait for each other's goals).
    """
    if not 1 <= horizon <= window:
        raise SolverError(f"rhcr: need 1 <= horizon <= window, got {horizon} and {window}")
    started = time.perf_counter()
    deadline = started + (float("inf") if time_limit is None else float(time_limit))
    solver = WindowedSolver(instance.grid.obstacles)
    if max_steps is None:
        max_steps = 4 * (solver.height + solver.width)
    goals = solver.cells(instance.goals)
    trajectory = [solver.cells(instance.starts)]  # joint cells, step by step
    # The goals' BFS fields, which the windowed solver keeps for its heuristic anyway.
    lower_bound = sum(solver.distances(g)[s] for s, g in zip(trajectory[0], goals))
    nodes = calls = 0
    while trajectory[-1] != goals:
        if len(trajectory) > max_steps:
            raise SolverTimeout(f"rhcr: robots still off their goals after {max_steps} steps")
        left = deadline - time.perf_counter()
        if left <= 0:
            raise SolverTimeout(f"rhcr: unsolved within {time_limit:g} s")
        plan = solver.solve(trajectory[-1], goals, window, left)
        nodes, calls = nodes + plan.high_level_nodes, calls + plan.low_level_calls
        if not plan.solved:
            raise SolverTimeout(
                f"rhcr: windowed PBS found no conflict-free window at step {len(trajectory) - 1}"
            )
        for t in range(1, horizon + 1):
            trajectory.append([cell_at(path, t) for path in plan.paths])
            if trajectory[-1] == goals:
                break
    joint = np.array(trajectory, dtype=np.int64)  # T x N, T - 1 steps
    off_goal = joint != np.array(goals, dtype=np.int64)
    # Each robot's cost: its last arrival (after it, it stays; trailing waits are trimmed).
    costs = np.where(off_goal.any(axis=0), len(joint) - np.argmax(off_goal[::-1], axis=0), 0)
    paths = [
        np.stack(np.divmod(joint[: cost + 1, agent], solver.width), axis=-1)
        for agent, cost in enumerate(costs.tolist())
    ]
    return Solution(
        paths=paths,
        sum_of_costs=int(costs.sum()),
        makespan=int(costs.max(initial=0)),
        solver="rhcr",
        optimal=False,
        suboptimality_bound=math.inf,
        lower_bound=int(lower_bound),
        runtime_s=time.perf_counter() - started,
        high_level_nodes=nodes,
        low_level_expansions=0,
        stats={"low_level_calls": calls, "window": window, "horizon": horizon},
    )
