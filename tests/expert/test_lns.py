"""The large neighbourhood search that shortens LaCAM's plans: valid plans at every round, a sum of
costs that never rises, deterministic, and in crowded mazes well below LaCAM's."""

from __future__ import annotations

import numpy as np
import pytest
from support import assert_valid_plan

from tokf.expert import solve
from tokf.expert.lns import refine
from tokf.world import GridMap, Instance, sample_instance


def crowded_maze(num_agents: int, seed: int) -> Instance:
    rng = np.random.default_rng(seed)
    return sample_instance(GridMap.maze(20, 20, 0.3, rng), num_agents, rng)


@pytest.mark.parametrize("rounds", [1, 5, 60])
def test_refined_plans_are_valid_and_never_longer(rounds):
    instance = crowded_maze(32, seed=0)
    lacam = solve(instance, "lacam", swap=True, time_limit=None, node_limit=200_000)
    refined = refine(instance, lacam, rounds, seed=1)
    assert_valid_plan(instance, refined)
    assert instance.lower_bounds().sum() <= refined.sum_of_costs <= lacam.sum_of_costs
    assert refined.stats["refine_from"] == lacam.sum_of_costs
    assert refined.solver == "lacam" and refined.stats["refine_rounds"] <= rounds


def test_crowded_maze_plans_come_much_closer_to_the_lower_bound():
    instance = crowded_maze(32, seed=0)
    lacam = solve(instance, "lacam", swap=True, time_limit=None, node_limit=200_000)
    refined = refine(instance, lacam, 60, seed=1)
    excess = refined.sum_of_costs - instance.lower_bounds().sum()
    assert excess < 0.75 * (lacam.sum_of_costs - instance.lower_bounds().sum())
    again = refine(instance, lacam, 60, seed=1)
    assert [p.tolist() for p in again.paths] == [p.tolist() for p in refined.paths]


def test_small_instance_stays_at_or_above_the_optimum():
    rng = np.random.default_rng(4)
    instance = sample_instance(GridMap.random(8, 8, 0.15, rng), 8, rng)
    refined = refine(instance, solve(instance, "lacam"), 40, seed=0)
    assert_valid_plan(instance, refined)
    assert refined.sum_of_costs >= solve(instance, "cbs").sum_of_costs


def test_a_plan_of_shortest_paths_ends_the_search_at_once():
    instance = Instance(GridMap.from_rows("....\n....\n...."), np.array([[0, 0], [2, 0]]),
                        np.array([[0, 3], [2, 3]]))
    refined = refine(instance, solve(instance, "cbs"), 10)
    assert refined.stats["refine_rounds"] == 0 and refined.sum_of_costs == 6 and refined.optimal


def test_negative_rounds_are_an_error():
    instance = crowded_maze(8, seed=2)
    with pytest.raises(ValueError, match="rounds"):
        refine(instance, solve(instance, "lacam"), -1)
