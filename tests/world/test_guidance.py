"""Traffic guidance: distances under prices that follow where robots stand and flow."""

from __future__ import annotations

import numpy as np
import pytest

from tokf.world.grid import FAR, distance_fields
from tokf.world.guidance import MEMORY_STEPS, TrafficGuidance


def every_cell(batch: int, robots: int, height: int, width: int):
    rows, cols = np.indices((height, width)).reshape(2, 1, 1, -1)
    shape = (batch, robots, height * width)
    return np.broadcast_to(rows, shape), np.broadcast_to(cols, shape)


def test_without_traffic_the_distances_are_the_bfs_ones():
    rng = np.random.default_rng(0)
    obstacles = rng.random((2, 7, 9)) < 0.2
    goals = np.stack([np.argwhere(~grid)[[0, -1]] for grid in obstacles])
    guidance = TrafficGuidance(obstacles, weight=3.0)  # no robot seen yet: every price is 1
    rows, cols = every_cell(2, 2, 7, 9)
    priced = guidance.at(goals, rows, cols).reshape(2, 2, 7, 9)
    bfs = distance_fields(obstacles, goals)
    assert np.array_equal(np.where(bfs < 0, FAR, bfs), priced)


def test_a_crowded_cell_and_a_flow_against_cost_more():
    obstacles = np.zeros((1, 3, 3), dtype=bool)
    goal = np.array([[[0, 0]]])
    guidance = TrafficGuidance(obstacles, weight=1.0)
    # a robot stands on (0, 1) every step: entering it costs 1 + its occupancy
    for _ in range(MEMORY_STEPS * 4):
        guidance.observe(np.array([[[0, 1]]]))
    occupancy = guidance.occupancy[0, 0, 1]
    assert occupancy == pytest.approx(1 - (1 - 1 / MEMORY_STEPS) ** (MEMORY_STEPS * 4))
    rows, cols = every_cell(1, 1, 3, 3)
    priced = guidance.at(goal, rows, cols).reshape(3, 3)
    # (0, 2) -> (0, 1) -> (0, 0) costs 1 + occupancy + 1, cheaper than the 4-step detour
    assert priced[0, 2] == pytest.approx(min(2 + occupancy, 4.0))


def test_robots_flowing_one_way_price_the_way_back():
    obstacles = np.zeros((1, 1, 4), dtype=bool)
    guidance = TrafficGuidance(obstacles, weight=2.0)
    for step in range(8):  # a robot walks east along the row, again and again
        guidance.observe(np.array([[[0, step % 4]]]))
    prices = guidance.costs(0)
    east, west = 3, 1
    assert prices[east, 0, 1] < prices[west, 0, 2]  # with the flow cheaper than against it
    assert np.isinf(prices[east, 0, 3])  # off the map


def test_a_rollout_with_traffic_is_valid_and_changes_moves():
    from support import random_cases

    from tokf.rollout.execution import Execution
    from tokf.rollout.pibt import PibtPolicy
    from tokf.rollout.rollout import rollout
    from tokf.world import check_paths

    obstacles, starts, goals = random_cases(batch=2, num_agents=12, size=10, seed=3)
    runs = {}
    for weight in (0.0, 2.0):
        policy = PibtPolicy(Execution(shield="pibt", traffic_weight=weight))
        runs[weight] = rollout(policy, obstacles, starts, goals, np.array([60, 60]))
        for case, outcome in enumerate(runs[weight]):
            assert not check_paths(obstacles[case], starts[case], None, outcome.paths)
    assert any(
        not np.array_equal(a.paths, b.paths) for a, b in zip(runs[0.0], runs[2.0])
    )  # the prices change some robot's way
    assert "traffic x2" in Execution(shield="pibt", traffic_weight=2).label()
    with pytest.raises(ValueError, match="traffic_weight"):
        Execution(traffic_weight=-1)


def test_local_prices_know_only_what_the_robots_component_knows():
    # one row of 30 cells; robot 0 heads west from the east end, robot 1 and 2 stand still at
    # the west end, out of robot 0's communication radius (7) but within each other's
    obstacles = np.zeros((1, 1, 30), dtype=bool)
    positions = np.array([[[0, 29], [0, 1], [0, 2]]])
    goals = np.array([[[0, 0], [0, 0], [0, 0]]])
    rows, cols = np.zeros((1, 3, 1), dtype=np.int64), np.full((1, 3, 1), 3)
    seen = {}
    for local in (False, True):
        guidance = TrafficGuidance(obstacles, weight=1.0, local=local)
        for _ in range(MEMORY_STEPS):
            guidance.observe(positions)
        seen[local] = guidance.at(goals, rows, cols)[0, :, 0]  # from cell 3 to cell 0
    assert seen[False][0] > 3.5  # the global prices count the crowd on cells 1 and 2
    assert seen[True][0] == pytest.approx(3.0)  # robot 0 hears nothing of it
    assert seen[True][1] == pytest.approx(seen[False][1])  # robot 1's component is the crowd
