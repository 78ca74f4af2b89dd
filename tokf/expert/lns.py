"""Anytime refinement of a joint plan by large neighbourhood search (MAPF-LNS; Li, Chen, Harabor,
Stuckey and Koenig, IJCAI 2021), the way LaCAM* and MAPF-GPT's labels shorten LaCAM's plans.

LaCAM's plans are complete, not short: in crowded one-cell corridors their sums of costs are
twice the lower bound, and a policy that imitates them learns the detours. Each round takes a
neighbourhood of a few agents, forgets their paths and replans them one after another (in a
random order) by space-time A*, every other path a hard constraint; the new paths are kept when
their sum of costs is lower. Every plan in between stays conflict-free, so the refinement can stop
at any round.

The neighbourhood is MAPF-LNS's agent-based one, simplified: a delayed agent (drawn with
probability proportional to its delay over its BFS distance) and agents whose paths cross its
path's cells (the ones likeliest to be in its way), then the agents nearest its start.
"""

from __future__ import annotations

import math
import time

import numpy as np

from tokf.expert.astar import ConstraintTable, SearchSpace, space_time_astar
from tokf.expert.solution import Solution
from tokf.world.instance import Instance

NEIGHBOURHOOD_SIZE = 8  # MAPF-LNS's default


def refine(
    instance: Instance,
    solution: Solution,
    rounds: int,
    time_limit: float | None = None,
    seed: int = 0,
    size: int = NEIGHBOURHOOD_SIZE,
) -> Solution:
    """``solution`` shortened by up to ``rounds`` rounds of large neighbourhood search (fewer
    where every agent is already on a shortest path, or past ``time_limit`` s). Deterministic for
    a given ``seed`` and ``rounds``; the sum of costs never rises."""
    if rounds < 0 or size < 1:
        raise ValueError(f"refine: rounds must be >= 0 and size >= 1, got {rounds}, {size}")
    started = time.perf_counter()
    deadline = math.inf if time_limit is None else started + float(time_limit)
    space = SearchSpace(instance)
    width = space.width
    paths = [tuple((path[:, 0] * width + path[:, 1]).tolist()) for path in solution.paths]
    distances = [space.heuristics[a][space.starts[a]] for a in range(space.num_agents)]
    rng = np.random.default_rng(seed)
    improved = tried = 0
    for _ in range(rounds):
        if time.perf_counter() > deadline:
            break
        delays = np.array([len(p) - 1 - d for p, d in zip(paths, distances)], dtype=np.float64)
        if not delays.any():
            break  # every agent on a shortest path: the plan is optimal
        tried += 1
        group = _neighbourhood(space, paths, delays, size, rng)
        replanned = _replan(space, paths, group, rng)
        if replanned is not None and sum(map(len, replanned.values())) < sum(
            len(paths[a]) for a in group
        ):
            for agent, path in replanned.items():
                paths[agent] = path
            improved += 1
    costs = [len(path) - 1 for path in paths]
    stats = dict(solution.stats)
    stats.update(refine_rounds=tried, refine_improved=improved,
                 refine_from=int(solution.sum_of_costs))
    return Solution(
        paths=[space.to_rowcol(path) for path in paths],
        sum_of_costs=int(sum(costs)),
        makespan=int(max(costs, default=0)),
        solver=solution.solver,
        optimal=solution.optimal or int(sum(costs)) == int(sum(distances)),
        suboptimality_bound=solution.suboptimality_bound,
        lower_bound=max(int(solution.lower_bound), int(sum(distances))),
        runtime_s=solution.runtime_s + time.perf_counter() - started,
        high_level_nodes=solution.high_level_nodes,
        low_level_expansions=solution.low_level_expansions,
        stats=stats,
    )


def _neighbourhood(
    space: SearchSpace,
    paths: list[tuple[int, ...]],
    delays: np.ndarray,
    size: int,
    rng: np.random.Generator,
) -> list[int]:
    """A delayed agent and up to ``size - 1`` agents crossing its path, then its nearest."""
    agent = int(rng.choice(len(paths), p=delays / delays.sum()))
    cells = set(paths[agent])
    crossing = [b for b, path in enumerate(paths) if b != agent and not cells.isdisjoint(path)]
    chosen = [agent] + [int(b) for b in rng.permutation(crossing)[: size - 1]]
    if len(chosen) < min(size, len(paths)):
        start = space.starts[agent]
        others = sorted(
            (b for b in range(len(paths)) if b not in chosen),
            key=lambda b: space.manhattan(space.starts[b], start),
        )
        chosen += others[: size - len(chosen)]
    return chosen


def _replan(
    space: SearchSpace, paths: list[tuple[int, ...]], group: list[int], rng: np.random.Generator
) -> dict[int, tuple[int, ...]] | None:
    """Prioritized planning of ``group`` (a random order) around every other agent's path: the
    new paths, or None where one of them has no path."""
    n = space.num_cells
    kept = set(range(len(paths))) - set(group)
    vertex: set[int] = set()
    edge: set[int] = set()
    parked: dict[int, int] = {}
    last_visit: dict[int, int] = {}  # cell -> the last time a kept or replanned path is on it
    horizon = 0

    def reserve(path: tuple[int, ...]) -> None:
        nonlocal horizon
        last = len(path) - 1
        horizon = max(horizon, last)
        for t, cell in enumerate(path):
            vertex.add(t * n + cell)
            if last_visit.get(cell, -1) < t:
                last_visit[cell] = t
            if t and path[t - 1] != cell:  # block the swap: cell -> previous, arriving at t
                edge.add((t * n + cell) * n + path[t - 1])
        parked[path[-1]] = last

    for agent in kept:
        reserve(paths[agent])
    found: dict[int, tuple[int, ...]] = {}
    for agent in rng.permutation(group).tolist():
        goal = space.goals[agent]
        table = ConstraintTable(None, goal, n)
        table.vertex, table.edge, table.range = vertex, edge, parked
        table.min_end = last_visit.get(goal, -1) + 1
        table.t_last = max(horizon, table.min_end)
        result = space_time_astar(space, agent, table, None)
        if result.path is None:
            return None
        found[agent] = result.path
        reserve(result.path)
    return found


__all__ = ["NEIGHBOURHOOD_SIZE", "refine"]
