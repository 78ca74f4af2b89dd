"""The expert of SPEC §4: optimal CBS (with CBSH2-style improvements), bounded ECBS, and
LaCAM for instances of hundreds to thousands of agents (complete, not optimal), and RHCR's
rolling windowed PBS executed to the end (``solver="rhcr"``: plans close to the lower bound in
dense crowds, incomplete). :func:`tokf.expert.lns.refine` shortens any plan by large
neighbourhood search (MAPF-LNS), the way LaCAM* refines LaCAM's.

>>> solution = solve(instance, solver="cbs", time_limit=30.0)   # doctest: +SKIP
>>> solution = solve_with_fallback(instance, ["cbs", "ecbs"], node_limit=2000)  # doctest: +SKIP
>>> solution = solve_fitting(instance)   # CBS where it can finish, LaCAM beyond  # doctest: +SKIP

Only numpy and :mod:`tokf.world` are needed. Results are deterministic: the same instance and
``node_limit`` give the same paths on every run; the wall clock only decides the time-out.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence

from tokf.expert.astar import SearchSpace
from tokf.expert.cbs import CBS, Deadline, Shared
from tokf.expert.ecbs import ECBS
from tokf.expert.solution import Solution, SolverError, SolverTimeout
from tokf.world.instance import Instance

log = logging.getLogger(__name__)

SOLVERS = ("cbs", "ecbs", "lacam", "rhcr")

# solve_fitting's budget for CBS. Its root alone (an A* per agent, then the conflicts among
# them) grows with the team: at a thousand robots it takes longer than LaCAM's whole plan, so
# beyond CBS_MAX_AGENTS CBS is not tried at all. Below, a node budget decides when it gives up
# (the clock is only the safety net), so an instance gets the same reference on any machine.
CBS_MAX_AGENTS = 100
CBS_NODE_LIMIT = 1000

__all__ = [
    "CBS_MAX_AGENTS",
    "CBS_NODE_LIMIT",
    "SOLVERS",
    "Solution",
    "SolverError",
    "SolverTimeout",
    "solve",
    "solve_fitting",
    "solve_with_fallback",
]


def solve(
    instance: Instance,
    solver: str = "cbs",
    time_limit: float | None = 30.0,
    node_limit: int | None = None,
    weight: float = 1.1,
    swap: bool = False,
    window: int = 10,
    horizon: int = 5,
) -> Solution:
    """Plan conflict-free paths for every agent of ``instance``.

    ``solver="cbs"`` is optimal in sum of costs; ``"ecbs"`` is bounded-suboptimal (cost at most
    ``weight`` times the optimum); ``"lacam"`` is complete with no bound on cost, for
    instances beyond CBS (``node_limit`` counts its configurations). Raises
    :class:`SolverTimeout` when ``time_limit`` seconds of wall clock or ``node_limit``
    high-level expansions pass without a solution. ``swap`` (LaCAM only): its configurations
    come from PIBT with swap (:class:`tokf.world.pibt.SwapGuide`), LaCAM2's generator.
    ``"rhcr"``: RHCR's windowed PBS (``window`` steps conflict-free, ``horizon`` executed, then
    replanned) run until every agent is on its goal
    (:func:`tokf.expert.rhcr.solve_rolling_horizon`; ``node_limit`` does not apply).
    """
    if solver not in SOLVERS:
        raise SolverError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if solver == "ecbs" and not weight >= 1.0:
        raise SolverError(f"ecbs: weight must be >= 1, got {weight}")
    if solver == "lacam":
        from tokf.expert.lacam import solve_lacam

        return solve_lacam(instance, time_limit=time_limit, node_limit=node_limit, swap=swap)
    if solver == "rhcr":
        from tokf.expert.rhcr import solve_rolling_horizon

        return solve_rolling_horizon(instance, window, horizon, time_limit)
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


def solve_with_fallback(
    instance: Instance,
    solvers: Sequence[str],
    time_limit: float | None = 30.0,
    node_limit: int | None = None,
    weight: float = 1.1,
    swap: bool = False,
    window: int = 10,
    horizon: int = 5,
) -> Solution:
    """The plan of the first of ``solvers`` that finds one, each tried in turn with the same
    budget and options (see :func:`solve`); the solution's ``solver`` names the one that did.

    Raises :class:`SolverTimeout` when every solver ran out of budget, :class:`SolverError`
    when one failed otherwise (an unsolvable instance); the message gives each solver's
    failure. An unknown solver name is an error before any solver runs.
    """
    if not solvers:
        raise ValueError("solve_with_fallback needs at least one solver")
    unknown = [solver for solver in solvers if solver not in SOLVERS]
    if unknown:
        raise SolverError(f"unknown solver {unknown[0]!r}; choose one of {', '.join(SOLVERS)}")
    failures: list[SolverError] = []
    for solver in solvers:
        try:
            return solve(
                instance,
                solver,
                time_limit=time_limit,
                node_limit=node_limit,
                weight=weight,
                swap=swap,
                window=window,
                horizon=horizon,
            )
        except SolverError as error:
            failures.append(error)
            if len(failures) < len(solvers):
                log.debug("%s; trying %s", error, solvers[len(failures)])
    timed_out = all(isinstance(failure, SolverTimeout) for failure in failures)
    raise (SolverTimeout if timed_out else SolverError)("; ".join(map(str, failures)))


def solve_fitting(
    instance: Instance,
    time_limit: float | None = 30.0,
    cbs_max_agents: int = CBS_MAX_AGENTS,
    cbs_node_limit: int | None = CBS_NODE_LIMIT,
) -> Solution:
    """A reference plan that fits the instance: CBS's optimum where CBS can finish, LaCAM's
    plan beyond.

    CBS is tried only on instances of at most ``cbs_max_agents`` agents, within
    ``cbs_node_limit`` high-level nodes and ``time_limit`` seconds; LaCAM plans the others
    and those CBS gives up on, within ``time_limit`` (and no node limit: its nodes are
    configurations, not CBS's). The solution's ``solver`` says which planned it. Raises
    :class:`SolverTimeout` when LaCAM runs out of time too, :class:`SolverError` when the
    instance has no solution.
    """
    if instance.num_agents <= cbs_max_agents:
        try:
            return solve(instance, "cbs", time_limit=time_limit, node_limit=cbs_node_limit)
        except SolverTimeout as error:
            log.debug("%s; trying lacam", error)
    return solve(instance, "lacam", time_limit=time_limit)
