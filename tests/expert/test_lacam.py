"""LaCAM, the large-instance expert: valid plans, completeness where PIBT alone fails, the
cost against CBS's optimum, budgets and unsolvable instances."""

from __future__ import annotations

import numpy as np
import pytest
from support import assert_valid_plan

from tokf.expert import SolverError, SolverTimeout, solve
from tokf.expert.lacam import solve_lacam
from tokf.rollout.policy import load_policy
from tokf.rollout.rollout import rollout
from tokf.world import GridMap, Instance, sample_instance


def make(rows: str, starts, goals) -> Instance:
    return Instance(GridMap.from_rows(rows), np.array(starts), np.array(goals))


def test_solves_what_greedy_pibt_cannot():
    # Three agents around a one-cell door: greedy PIBT cycles for ever, LaCAM's constraints
    # steer it out.
    instance = make("...\n@.@\n...", [(2, 1), (0, 2), (2, 0)], [(0, 1), (2, 2), (2, 1)])
    pibt = rollout(
        load_policy("pibt"),
        instance.grid.obstacles[None],
        instance.starts[None],
        instance.goals[None],
        np.array([300]),
    )
    assert not pibt[0].success
    solution = solve(instance, "lacam")
    assert_valid_plan(instance, solution)
    assert solution.solver == "lacam" and not solution.optimal
    assert solution.sum_of_costs >= solve(instance, "cbs").sum_of_costs


def test_corridor_swap_through_side_pocket():
    instance = make(".....\n@@.@@", [(0, 0), (0, 4)], [(0, 4), (0, 0)])
    solution = solve(instance, "lacam")
    assert_valid_plan(instance, solution)
    assert solution.sum_of_costs >= 11  # CBS's optimum (tests/expert/test_cbs.py)


def test_swap_generates_better_configurations_in_corridors():
    # PIBT with swap as LaCAM's generator (LaCAM2): the two agents back into the pocket in
    # turn instead of being pushed around, and the plan is CBS's optimum; without it, 13.
    instance = make(".....\n@@.@@", [(0, 0), (0, 4)], [(0, 4), (0, 0)])
    plain, swapped = (solve_lacam(instance, swap=swap) for swap in (False, True))
    assert_valid_plan(instance, swapped)
    assert swapped.sum_of_costs == 11 < plain.sum_of_costs


@pytest.mark.parametrize("num_agents", [16, 32])
def test_swap_plans_on_mazes_are_valid(num_agents):
    rng = np.random.default_rng(num_agents)
    instance = sample_instance(GridMap.maze(20, 20, 0.3, rng), num_agents, rng)
    assert_valid_plan(instance, solve_lacam(instance, swap=True, time_limit=None, node_limit=20000))


def test_unsolvable_instance_is_an_error():
    # Two agents swapping in a two-cell corridor: LaCAM exhausts every configuration.
    instance = make("..", [(0, 0), (0, 1)], [(0, 1), (0, 0)])
    with pytest.raises(SolverError, match="no solution"):
        solve(instance, "lacam")


def test_budget_raises_timeout():
    rng = np.random.default_rng(3)
    grid = GridMap.random(20, 20, 0.1, rng)
    instance = sample_instance(grid, 30, rng)
    with pytest.raises(SolverTimeout, match="lacam"):
        solve(instance, "lacam", node_limit=2)


@pytest.mark.parametrize("num_agents", [10, 40, 120])
def test_random_instances_valid_and_deterministic(num_agents):
    rng = np.random.default_rng(num_agents)
    grid = GridMap.random(20, 20, 0.1, rng)
    instance = sample_instance(grid, num_agents, rng)
    solution = solve(instance, "lacam")
    assert_valid_plan(instance, solution)
    again = solve(instance, "lacam")
    assert [p.tolist() for p in again.paths] == [p.tolist() for p in solution.paths]
    if num_agents == 10:
        assert solution.sum_of_costs >= solve(instance, "cbs").sum_of_costs


def test_swap_reads_lacams_own_table_as_the_store_would():
    # LaCAM's swap guide reads its padded table (each goal searched once): on every free cell,
    # an agent's distance is the store's guide's, and where the goal cannot be reached (the
    # cells cut off on the right) both read a distance larger than any on the map.
    from tokf.expert.lacam import LaCAM
    from tokf.world.fields import GoalFields
    from tokf.world.pibt import swap_guides

    instance = make("....@.\n.@..@.\n.....@\n..@.@.", [(0, 0), (3, 3)], [(2, 3), (0, 1)])
    obstacles = instance.grid.obstacles
    guide = LaCAM(instance, swap=True).swap
    (store,) = swap_guides(GoalFields(obstacles[None], instance.goals[None]))
    assert guide.goals == store.goals and guide.free == store.free
    for agent in range(instance.num_agents):
        for cell in np.flatnonzero(~obstacles.ravel()).tolist():
            ours, theirs = guide.to_goal(agent, cell), store.to_goal(agent, cell)
            assert ours == theirs or min(ours, theirs) > obstacles.size
    assert guide.to_goal(0, 5) > obstacles.size  # (0, 5): off the goal's component


@pytest.mark.parametrize(("swap", "expected"), [(False, (1676, 171, 533)), (True, (1423, 76, 75))])
def test_maze_plan_pinned(swap, expected):
    # Sum of costs, configurations and PIBT calls of a maze instance that needs constraints,
    # as LaCAM found them before its nodes held their candidates as rankings and its table
    # came from one BFS: how the search holds its data must not change a move.
    rng = np.random.default_rng(32)
    instance = sample_instance(GridMap.maze(20, 20, 0.3, rng), 32, rng)
    solution = solve_lacam(instance, swap=swap, time_limit=None)
    assert_valid_plan(instance, solution)
    found = (solution.sum_of_costs, solution.high_level_nodes, solution.low_level_expansions)
    assert found == expected
