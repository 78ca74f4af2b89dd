"""The expert of SPEC §4: optimal CBS (with CBSH2-style improvements), bounded ECBS, and
LaCAM for instances of hundreds to thousands of agents (complete, not optimal).

>>> solution = solve(instance, solver="cbs", time_limit=30.0)   # doctest: +SKIP

Only numpy and :mod:`tokf.world` are needed. Results are deterministic: the same instance and
``node_limit`` give the same paths on every run; the wall clock only decides the time-out.
"""

from __future__ import annotations

import logging
import math
import time

from tokf.expert.astar import SearchSpace
from tokf.expert.cbs import CBS, Deadline, Shared
from tokf.expert.ecbs import ECBS
from tokf.expert.solution import Solution, SolverError, SolverTimeout
from tokf.world.instance import Instance

log = logging.getLogger(__name__)

SOLVERS = ("cbs", "ecbs", "lacam")

__all__ = ["SOLVERS", "Solution", "SolverError", "SolverTimeout", "solve"]


def solve(
    instance: Instance,
    solver: str = "cbs",
    time_limit: float | None = 30.0,
    node_limit: int | None = None,
    weight: float = 1.1,
    swap: bool = False,
) -> Solution:
    """Plan conflict-free paths for every agent of ``instance``.

    ``solver="cbs"`` is optimal in sum of costs; ``"ecbs"`` is bounded-suboptimal (cost at most
    ``weight`` times the optimum); ``"lacam"`` is complete with no bound on cost, for
    instances beyond CBS (``node_limit`` counts its configurations). Raises
    :class:`SolverTimeout` when ``time_limit`` seconds of wall clock or ``node_limit``
    high-level expansions pass without a solution. ``swap`` (LaCAM only): its configurations
    come from PIBT with swap (:class:`tokf.world.pibt.SwapGuide`), LaCAM2's generator.
    """
    if solver not in SOLVERS:
        raise SolverError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if solver == "ecbs" and not weight >= 1.0:
        raise SolverError(f"ecbs: weight must be >= 1, got {weight}")
    if solver == "lacam":
        from tokf.expert.lacam import solve_lacam

        return solve_lacam(instance, time_limit=time_limit, node_limit=node_limit, swap=swap)
    started = time.perf_counter()
    limit = math.inf if time_limit is None else float(time_limit)
    space = SearchSpace(instance)
    shared = Shared(space, started + limit)
    agents = list(range(space.num_agents))
    search: CBS | ECBS
    if solver == "cbs":
        search = CBS(shared, agents, [None] * space.num_agents, None, node_limit)
    else:
        search = ECBS(shared, weight, node_limit)
    try:
        result = search.run()
    except Deadline:
        raise SolverTimeout(
            f"{solver}: unsolved within {limit:g} s ({search.expanded} high-level nodes)"
        ) from None
    runtime = time.perf_counter() - started
    if not result.solved:
        if node_limit is None or search.expanded < node_limit:
            raise SolverError(f"{solver}: the instance has no solution")
        raise SolverTimeout(
            f"{solver}: unsolved within the node limit of {node_limit} "
            f"({search.expanded} high-level nodes, {runtime:.2f} s)"
        )
    costs = [len(path) - 1 for path in result.paths]
    solution = Solution(
        paths=[space.to_rowcol(path) for path in result.paths],
        sum_of_costs=int(sum(costs)),
        makespan=int(max(costs)),
        solver=solver,
        optimal=solver == "cbs",
        suboptimality_bound=1.0 if solver == "cbs" else float(weight),
        lower_bound=int(result.lower_bound),
        runtime_s=runtime,
        high_level_nodes=search.expanded,
        low_level_expansions=shared.low_level_expansions,
        stats={"low_level_calls": shared.low_level_calls},
    )
    log.debug(
        "%s: %d agents, soc %d, %d nodes, %.3f s",
        solver,
        len(costs),
        solution.sum_of_costs,
        solution.high_level_nodes,
        runtime,
    )
    return solution
