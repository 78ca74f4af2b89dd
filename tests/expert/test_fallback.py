"""Solver chains: ``solve_with_fallback`` (the first solver that plans wins) and
``solve_fitting`` (CBS where it can finish within a budget scaled to the team, ECBS or LaCAM
refined by LNS beyond, each plan with the bound it is proved within)."""

from __future__ import annotations

import numpy as np
import pytest

from tokf.expert import (
    CBS_NODE_LIMIT,
    SolverError,
    SolverTimeout,
    cbs_node_budget,
    proven,
    solve,
    solve_fitting,
    solve_with_fallback,
)
from tokf.world import GridMap, Instance, sample_instance


def make(rows: str, starts, goals) -> Instance:
    return Instance(GridMap.from_rows(rows), np.array(starts), np.array(goals))


def crowded() -> Instance:
    # Thirty robots on a 20x20 map: CBS needs 11 high-level nodes, ECBS (w=1.1) 3 and LaCAM
    # 26 configurations.
    rng = np.random.default_rng(3)
    return sample_instance(GridMap.random(20, 20, 0.1, rng), 30, rng)


def test_the_first_solver_that_plans_wins():
    instance = make(".....\n@@.@@", [(0, 0), (0, 4)], [(0, 4), (0, 0)])
    solution = solve_with_fallback(instance, ["cbs", "lacam"])
    assert solution.solver == "cbs" and solution.optimal
    assert [p.tolist() for p in solution.paths] == [p.tolist() for p in solve(instance).paths]


def test_the_fallback_plans_where_the_budget_runs_out():
    instance = crowded()
    solution = solve_with_fallback(instance, ["cbs", "ecbs"], node_limit=5)
    alone = solve(instance, "ecbs", node_limit=5)
    assert solution.solver == "ecbs" and solution.suboptimality_bound == 1.1
    assert [p.tolist() for p in solution.paths] == [p.tolist() for p in alone.paths]


def test_every_solver_gets_the_same_budget():
    # node_limit counts LaCAM's configurations too: five are not enough for this instance.
    with pytest.raises(SolverTimeout, match=r"^cbs: .*node limit of 5.*; lacam: "):
        solve_with_fallback(crowded(), ["cbs", "lacam"], node_limit=5)


def test_every_failure_is_named_in_the_error():
    instance = crowded()
    with pytest.raises(SolverTimeout, match=r"cbs: .*node limit of 2.*; ecbs: .*node limit of 2"):
        solve_with_fallback(instance, ["cbs", "ecbs"], node_limit=2)
    # An unsolvable instance is not a time-out.
    swap = make("..", [(0, 0), (0, 1)], [(0, 1), (0, 0)])
    with pytest.raises(SolverError, match="no solution") as raised:
        solve_with_fallback(swap, ["cbs", "lacam"])
    assert not isinstance(raised.value, SolverTimeout)


def test_unknown_or_no_solvers_fail_before_any_search():
    instance = make("..", [(0, 0)], [(0, 1)])
    with pytest.raises(SolverError, match="unknown solver 'magic'"):
        solve_with_fallback(instance, ["cbs", "magic"])
    with pytest.raises(ValueError, match="at least one solver"):
        solve_with_fallback(instance, [])


def test_fitting_reference_is_cbs_where_it_finishes_and_bounded_beyond():
    small = make(".....\n@@.@@", [(0, 0), (0, 4)], [(0, 4), (0, 0)])
    optimum = solve_fitting(small)
    assert optimum.solver == "cbs" and optimum.optimal and optimum.suboptimality_bound == 1.0
    assert optimum.stats["gave_up"] == []
    beyond = solve_fitting(small, cbs_max_agents=1)  # too many for CBS: LaCAM, LNS can't shorten
    assert beyond.solver == "lacam" and not beyond.optimal
    # its bound: the sum of costs over the shortest paths' (8), the only lower bound there is
    assert beyond.sum_of_costs == 13 and beyond.lower_bound == 8
    assert beyond.suboptimality_bound == 13 / 8
    instance = crowded()
    assert solve_fitting(instance).solver == "cbs"


def test_where_cbs_gives_up_ecbs_plans_within_its_weight():
    instance = crowded()  # CBS needs 11 nodes, ECBS 3
    optimum = solve(instance).sum_of_costs
    ecbs = solve_fitting(instance, cbs_node_limit=5)
    assert ecbs.solver == "ecbs" and ecbs.stats["gave_up"] == ["cbs"]
    assert not ecbs.optimal and ecbs.sum_of_costs > optimum
    # the lower bound CBS proved before giving up counts: above the shortest paths' sum, and
    # the ratio to it tighter than ECBS's weight
    assert instance.lower_bounds().sum() < ecbs.lower_bound <= optimum
    assert ecbs.suboptimality_bound == ecbs.sum_of_costs / ecbs.lower_bound <= 1.1
    assert ecbs.sum_of_costs <= ecbs.suboptimality_bound * optimum


def test_beyond_ecbs_lacams_plan_is_shortened_by_lns_and_bounded():
    instance = crowded()
    optimum = solve(instance).sum_of_costs
    raw = solve(instance, "lacam")
    refined = solve_fitting(instance, cbs_node_limit=2)  # CBS and ECBS both give up
    assert refined.solver == "lacam" and refined.stats["gave_up"] == ["cbs", "ecbs"]
    assert refined.stats["refine_from"] == raw.sum_of_costs > refined.sum_of_costs >= optimum
    assert not refined.optimal
    assert instance.lower_bounds().sum() <= refined.lower_bound <= optimum
    assert refined.suboptimality_bound == refined.sum_of_costs / refined.lower_bound >= 1.0
    # LaCAM is not held to CBS's node budget: its nodes are configurations.
    assert refined.high_level_nodes > 2
    # without ECBS and LNS: LaCAM's own plan, bounded by the lower bound CBS proved
    plain = solve_fitting(instance, cbs_node_limit=2, weight=None, refine_rounds=0)
    assert plain.sum_of_costs == raw.sum_of_costs and plain.stats["gave_up"] == ["cbs"]
    assert plain.suboptimality_bound == raw.sum_of_costs / plain.lower_bound


def test_a_plan_that_meets_a_proved_lower_bound_is_optimal():
    instance = crowded()
    lacam = solve(instance, "lacam")
    assert not lacam.optimal and lacam.suboptimality_bound == float("inf")
    assert proven(lacam).suboptimality_bound == lacam.sum_of_costs / lacam.lower_bound
    met = proven(lacam, lower_bound=lacam.sum_of_costs)
    assert met.optimal and met.suboptimality_bound == 1.0


def test_cbs_budget_scales_with_the_team_and_the_time_limit():
    assert cbs_node_budget(40, 30.0) == 15_000
    assert cbs_node_budget(20, 30.0) == 30_000 and cbs_node_budget(40, 60.0) == 30_000
    assert cbs_node_budget(100, 30.0) == 6_000
    assert cbs_node_budget(100, 1.0) == CBS_NODE_LIMIT  # never below the old fixed budget
    assert cbs_node_budget(40, None) == cbs_node_budget(40, 30.0)


def hard_for_the_old_budget() -> Instance:
    # Forty robots on a 20x20 map (the draw of issue 39's measurement, 17th of 100): CBS
    # proves the optimum at its 1,116th high-level node, about a second.
    rng = np.random.default_rng([39, 40, 17])
    return sample_instance(GridMap.random(20, 20, 0.1, rng), 40, rng)


def test_the_scaled_budget_proves_what_the_old_one_gave_up_on():
    reference = solve_fitting(hard_for_the_old_budget())
    assert reference.solver == "cbs" and reference.optimal and reference.suboptimality_bound == 1.0
    # CBS is deterministic and stops where its node count reaches the budget: with the old
    # fixed 1,000 it gave up on this instance (and the reference was LaCAM's)
    assert reference.high_level_nodes == 1116 > CBS_NODE_LIMIT
