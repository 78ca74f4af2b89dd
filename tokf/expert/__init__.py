"""The expert of SPEC §4: optimal CBS (with CBSH2-style improvements), bounded ECBS, and
LaCAM for instances of hundreds to thousands of agents (complete, not optimal), and RHCR's
rolling windowed PBS executed to the end (``solver="rhcr"``: plans close to the lower bound in
dense crowds, incomplete). :func:`tokf.expert.lns.refine` shortens any plan by large
neighbourhood search (MAPF-LNS), the way LaCAM* refines LaCAM's.

>>> solution = solve(instance, solver="cbs", time_limit=30.0)   # doctest: +SKIP
>>> solution = solve_with_fallback(instance, ["cbs", "ecbs"], node_limit=2000)  # doctest: +SKIP
>>> solution = solve_fitting(instance)  # CBS where it can, ECBS or LaCAM + LNS  # doctest: +SKIP

Only numpy and :mod:`tokf.world` are needed. Results are deterministic: the same instance and
``node_limit`` give the same paths on every run; the wall clock only decides the time-out.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
import zlib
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
# The budget is about what CBS expands within the time limit: CBS_AGENT_NODES_PER_SECOND
# node-agents a second, over the team (a node's work grows with it). For 40 robots and 30 s it
# is 15,000 nodes: on 100 drawn 20x20 instances (10% obstacles) it proves the 98 optima the 30 s
# clock proved before `auto` (the hardest at its 9,778th node), where the fixed CBS_NODE_LIMIT
# of 1,000 proved 87 (issue 39).
CBS_MAX_AGENTS = 100
CBS_NODE_LIMIT = 1000  # the floor of the scaled budget (the fixed budget before issue 39)
CBS_AGENT_NODES_PER_SECOND = 20_000
# Beyond CBS: ECBS with this suboptimality weight (as the datasets' fallback), within the same
# budget, then LaCAM's plan shortened by LNS_ROUNDS rounds of large neighbourhood search where
# the search's distance tables stay small (agents x cells; at a thousand robots on 200 x 200 it
# would hold 40 M entries, so LaCAM's plan is kept as it is there).
ECBS_WEIGHT = 1.1
LNS_ROUNDS = 200
LNS_MAX_TABLE = 2_000_000

__all__ = [
    "CBS_AGENT_NODES_PER_SECOND",
    "CBS_MAX_AGENTS",
    "CBS_NODE_LIMIT",
    "ECBS_WEIGHT",
    "LNS_MAX_TABLE",
    "LNS_ROUNDS",
    "SOLVERS",
    "Solution",
    "SolverError",
    "SolverTimeout",
    "cbs_node_budget",
    "proven",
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
            f"{solver}: unsolved within {limit:g} s ({search.expanded} high-level nodes)",
            search.lower_bound,
        ) from None
    runtime = time.perf_counter() - started
    if not result.solved:
        if node_limit is None or search.expanded < node_limit:
            raise SolverError(f"{solver}: the instance has no solution")
        raise SolverTimeout(
            f"{solver}: unsolved within the node limit of {node_limit} "
            f"({search.expanded} high-level nodes, {runtime:.2f} s)",
            result.lower_bound,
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


def cbs_node_budget(num_agents: int, time_limit: float | None = 30.0) -> int:
    """CBS's node budget for a team of ``num_agents`` and a time limit (``None``: 30 s): what
    it expands within the limit, ``CBS_AGENT_NODES_PER_SECOND x time_limit / num_agents``,
    never below ``CBS_NODE_LIMIT``. 15,000 nodes for 40 robots within 30 s."""
    seconds = 30.0 if time_limit is None else float(time_limit)
    scaled = int(CBS_AGENT_NODES_PER_SECOND * seconds / max(int(num_agents), 1))
    return max(CBS_NODE_LIMIT, scaled)


def proven(solution: Solution, lower_bound: int = 0) -> Solution:
    """``solution`` with what is proved of it: its ``lower_bound`` the best of its own and
    ``lower_bound`` (e.g. that of a search that gave up on the instance), ``optimal`` where its
    sum of costs meets that bound, and ``suboptimality_bound`` the proved ratio to the optimum:
    1.0 where optimal, else the least of the solver's guarantee (ECBS's weight) and the sum of
    costs over the lower bound. Every solver's own lower bound is at least the sum of the
    agents' shortest-path lengths, so the ratio never exceeds the sum of costs over those."""
    bound = max(int(solution.lower_bound), int(lower_bound))
    optimal = bool(solution.optimal) or solution.sum_of_costs <= bound
    if optimal:
        ratio = 1.0
    elif bound > 0:
        ratio = min(float(solution.suboptimality_bound), solution.sum_of_costs / bound)
    else:
        ratio = float(solution.suboptimality_bound)
    return dataclasses.replace(
        solution,
        optimal=optimal,
        suboptimality_bound=ratio,
        lower_bound=solution.sum_of_costs if optimal else bound,
    )


def solve_fitting(
    instance: Instance,
    time_limit: float | None = 30.0,
    cbs_max_agents: int = CBS_MAX_AGENTS,
    cbs_node_limit: int | None = None,
    weight: float | None = ECBS_WEIGHT,
    refine_rounds: int = LNS_ROUNDS,
) -> Solution:
    """A reference plan that fits the instance, and what is proved of it (:func:`proven`):
    CBS's optimum where CBS can finish, the best bounded-suboptimal plan beyond.

    CBS is tried on instances of at most ``cbs_max_agents`` agents, within ``cbs_node_limit``
    high-level nodes (``None``: :func:`cbs_node_budget`, scaled to the team and the time limit)
    and ``time_limit`` seconds; where it gives up, ECBS with suboptimality ``weight`` (``None``:
    not tried) within the same budget; then LaCAM's plan (no node limit: its nodes are
    configurations, not CBS's) shortened by up to ``refine_rounds`` rounds of large neighbourhood
    search (:func:`tokf.expert.lns.refine`, seeded by the instance; skipped where agents x cells
    exceeds ``LNS_MAX_TABLE``). Each solver has ``time_limit`` seconds. The solution's ``solver``
    says which planned, ``optimal`` whether it is proved optimal, ``suboptimality_bound`` the
    ratio to the optimum it is proved within (the lower bound any search that gave up proved
    counts: CBS's is tighter than the shortest paths'), ``stats["gave_up"]`` the solvers that
    did. Raises :class:`SolverTimeout` when LaCAM runs out of time too, :class:`SolverError`
    when the instance has no solution.
    """
    lower_bound = 0
    gave_up: list[str] = []

    def fits(solution: Solution) -> Solution:
        solution = proven(solution, lower_bound)
        solution.stats = {**solution.stats, "gave_up": list(gave_up)}
        return solution

    if instance.num_agents <= cbs_max_agents:
        budget = cbs_node_budget(instance.num_agents, time_limit)
        budget = budget if cbs_node_limit is None else cbs_node_limit
        tries = [("cbs", 1.0)] + ([("ecbs", float(weight))] if weight is not None else [])
        for solver, w in tries:
            try:
                found = solve(instance, solver, time_limit=time_limit, node_limit=budget, weight=w)
            except SolverTimeout as error:
                lower_bound = max(lower_bound, error.lower_bound)
                gave_up.append(solver)
                log.debug("%s; trying the next solver", error)
            else:
                return fits(found)
    solution = solve(instance, "lacam", time_limit=time_limit)
    height, width = instance.grid.shape
    if (
        refine_rounds > 0
        and solution.sum_of_costs > max(solution.lower_bound, lower_bound)
        and instance.num_agents * height * width <= LNS_MAX_TABLE
    ):
        from tokf.expert.lns import refine

        # Seeded by the instance itself: the same instance gets the same plan on every run.
        seed = zlib.crc32(instance.starts.tobytes() + instance.goals.tobytes())
        solution = refine(instance, solution, refine_rounds, time_limit, seed=seed)
    return fits(solution)
