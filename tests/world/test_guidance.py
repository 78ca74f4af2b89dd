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
    for weight, window in ((0.0, 0), (2.0, 0), (2.0, 3)):
        policy = PibtPolicy(Execution(shield="pibt", traffic_weight=weight, traffic_window=window))
        runs[weight, window] = rollout(policy, obstacles, starts, goals, np.array([60, 60]))
        for case, outcome in enumerate(runs[weight, window]):
            assert not check_paths(obstacles[case], starts[case], None, outcome.paths)
    for priced in ((2.0, 0), (2.0, 3)):  # the prices change some robot's way
        assert any(not np.array_equal(a.paths, b.paths) for a, b in zip(runs[0.0, 0], runs[priced]))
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


def test_a_window_over_the_whole_map_prices_as_the_map_search_does():
    from tokf.world.fields import GoalFields

    rng = np.random.default_rng(4)
    obstacles = rng.random((1, 9, 11)) < 0.2
    obstacles[0, 4, 5] = False
    free = np.argwhere(~obstacles[0])
    goals = free[rng.choice(len(free), 3, replace=False)][None]
    positions = np.concatenate([free[:2], [[4, 5]]])[None]  # robot 2 in the middle
    window = TrafficGuidance(obstacles, 2.0, window=11, fields=GoalFields(obstacles, goals))
    whole = TrafficGuidance(obstacles, 2.0)
    for step in range(10):  # robots walking about: prices of occupancy and flow
        moved = np.clip(positions + [[[0, step % 3 - 1]]], 0, [8, 10])
        here = np.where(obstacles[0][moved[..., 0], moved[..., 1]][..., None], positions, moved)
        for guidance in (window, whole):
            guidance.observe(here)
    rows, cols = every_cell(1, 3, 9, 11)
    assert np.allclose(window.at(goals, rows, cols), whole.at(goals, rows, cols))


def test_a_window_prices_its_own_crowd_only_and_reads_far_beyond_its_rim():
    from tokf.world.fields import GoalFields

    obstacles = np.zeros((1, 3, 30), dtype=bool)
    goals = np.array([[[1, 0], [1, 0], [1, 0], [1, 0]]])
    # robot 0 at (1, 10) heading west; a crowd on (1, 8) and (1, 9) (inside its window of
    # radius 3) for one run, on (1, 2) and (1, 3) (outside) for the other
    values = {}
    for crowd in ((8, 9), (2, 3)):
        fields = GoalFields(obstacles, goals)
        guidance = TrafficGuidance(obstacles, 1.0, window=3, fields=fields)
        positions = np.array([[[1, 10], [1, crowd[0]], [1, crowd[1]], [0, 20]]])
        for _ in range(MEMORY_STEPS):
            guidance.observe(positions)
        rows, cols = (
            np.array([[[1, 1, 1, 1]]] * 4).reshape(1, 4, 4),
            np.array([[[9, 11, 13, 20]]] * 4).reshape(1, 4, 4),
        )
        values[crowd] = guidance.at(goals, rows, cols)[0, 0]
    inside, outside = values[(8, 9)], values[(2, 3)]
    assert inside[0] > 9.5  # the crowd on its way west is priced: more than its 9 BFS steps
    assert outside[0] == pytest.approx(9.0)  # beyond the rim the floor counts as empty
    assert inside[2] == pytest.approx(13.0)  # the rim keeps its BFS distance
    assert inside[3] == FAR == outside[3]  # outside the window: nothing to say
    with pytest.raises(ValueError, match="local"):
        TrafficGuidance(obstacles, 1.0, local=True, window=3, fields=fields)
    with pytest.raises(ValueError, match="fields"):
        TrafficGuidance(obstacles, 1.0, window=3)
    from tokf.rollout.execution import Execution

    assert (
        "traffic x4 window 5"
        in Execution(shield="pibt", traffic_weight=4, traffic_window=5).label()
    )
    with pytest.raises(ValueError, match="pick one"):
        Execution(shield="pibt", traffic_weight=4, traffic_window=5, traffic_local=True)
    with pytest.raises(ValueError, match="traffic_window"):
        Execution(shield="pibt", traffic_window=5)


def test_blocks_price_a_crowd_beyond_the_window():
    from tokf.world.fields import GoalFields

    # an open floor 9 x 40, the goal at the west end of the middle row; a crowd stands on rows
    # 0-5 of columns 10-15, far beyond the window (radius 3) of robot 0 at (4, 35): the way
    # home runs south of it, through the blocks (3 x 3) of rows 6-8
    obstacles = np.zeros((1, 9, 40), dtype=bool)
    crowd = [[row, col] for row in range(0, 6) for col in range(10, 16)]
    positions = np.array([[[4, 35], *crowd]])
    goals = np.zeros_like(positions)
    goals[..., 0] = 4
    north, south = [[[3, 35]]], [[[5, 35]]]
    values = {}
    for blocks in (0, 3):
        fields = GoalFields(obstacles, goals)
        guidance = TrafficGuidance(obstacles, 2.0, window=3, fields=fields, blocks=blocks)
        for _ in range(MEMORY_STEPS):
            guidance.observe(positions)
        rows = np.broadcast_to(np.array([north[0][0][0], south[0][0][0]]), (1, len(crowd) + 1, 2))
        cols = np.full((1, len(crowd) + 1, 2), 35)
        values[blocks] = guidance.at(goals, rows, cols)[0, 0]
    assert values[0][0] == pytest.approx(values[0][1])  # the window alone sees no difference
    assert values[3][0] > values[3][1] + 1  # the blocks: the north is the crowded way
    assert values[3][1] > values[0][1]  # the way south of the crowd is longer than the BFS one
    from tokf.rollout.execution import Execution

    assert (
        "traffic x4 window 8 blocks 2"
        in Execution(shield="pibt", traffic_weight=4, traffic_window=8, traffic_blocks=2).label()
    )
    with pytest.raises(ValueError, match="traffic_window"):
        Execution(shield="pibt", traffic_weight=4, traffic_blocks=2)
    with pytest.raises(ValueError, match="blocks"):
        TrafficGuidance(obstacles, 2.0, blocks=3)


def test_highways_alternate_over_the_lanes_and_skip_rows_of_shelves():
    from tokf.world.guidance import highway_against

    north, west, south, east = range(4)
    # rows 0 and 2 are aisles; row 1 is shelves crossed by one-cell vertical aisles only
    obstacles = np.array(
        [
            [0, 0, 0, 0, 0, 0, 0],
            [1, 0, 1, 1, 0, 1, 1],
            [0, 0, 0, 0, 0, 0, 0],
        ],
        dtype=bool,
    )
    against = highway_against(obstacles)
    assert against[west, 0].all() and not against[east, 0].any()  # lane 0 runs east
    assert against[east, 2].all() and not against[west, 2].any()  # lane 1 runs west
    assert not against[[west, east], 1].any()  # shelves: no lane, either way at one price
    # the column lanes: columns 1 and 4 (the vertical aisles) and every column whose free
    # cells mostly have a free neighbour in it (all but the shelves' 0, 2, 3, 5, 6)
    assert against[north, :, 1].all() and not against[south, :, 1].any()  # first: south
    assert against[south, :, 4].all() and not against[north, :, 4].any()  # second: north
    assert not against[[north, south]][:, :, [0, 2, 3, 5, 6]].any()


def test_highways_price_a_way_against_the_lane_over_the_one_with_it():
    from tokf.rollout.execution import Execution

    # an open floor of two rows: row 0 runs east, row 1 west; columns alternate too (column 0
    # south, 1 north, ..., 9 north). From (1, 0) to (1, 9) along row 1 is 9 moves against it
    # (9 x 3); up column 0 against it (3), east along row 0 (9), down column 9 against it (3):
    # 15, the cheapest
    obstacles = np.zeros((1, 2, 10), dtype=bool)
    goals = np.array([[[1, 9]]])
    guidance = TrafficGuidance(obstacles, 0.0, highways=2.0)
    plain = TrafficGuidance(obstacles, 0.0)
    start = (np.array([[[1]]]), np.array([[[0]]]))
    assert plain.at(goals, *start)[0, 0, 0] == pytest.approx(9.0)
    assert guidance.at(goals, *start)[0, 0, 0] == pytest.approx(3 + 9 + 3)
    # from (0, 8): east with row 0, then down column 9 against it; or down column 8 with it,
    # then east against row 1: 4 either way
    assert guidance.at(goals, np.array([[[0]]]), np.array([[[8]]]))[0, 0, 0] == pytest.approx(4)
    label = Execution(shield="pibt", traffic_window=8, highway_weight=2).label()
    assert "highways x2 window 8" in label and "traffic x" not in label
    assert "traffic x4 highways x2" in Execution(
        shield="pibt", traffic_weight=4, highway_weight=2
    ).label()
    with pytest.raises(ValueError, match="highway_weight"):
        Execution(highway_weight=-1)
    with pytest.raises(ValueError, match="highway"):
        TrafficGuidance(obstacles, 0.0, highways=-1.0)


def test_a_rollout_under_highways_is_valid_and_changes_moves():
    from support import random_cases

    from tokf.rollout.execution import Execution
    from tokf.rollout.pibt import PibtPolicy
    from tokf.rollout.rollout import rollout
    from tokf.world import check_paths

    obstacles, starts, goals = random_cases(batch=2, num_agents=12, size=10, seed=3)
    runs = {}
    for highways, window in ((0.0, 0), (2.0, 0), (2.0, 3)):
        execution = Execution(shield="pibt", highway_weight=highways, traffic_window=window)
        runs[highways, window] = rollout(
            PibtPolicy(execution), obstacles, starts, goals, np.array([60, 60])
        )
        for case, outcome in enumerate(runs[highways, window]):
            assert not check_paths(obstacles[case], starts[case], None, outcome.paths)
    for guided in ((2.0, 0), (2.0, 3)):
        assert any(not np.array_equal(a.paths, b.paths) for a, b in zip(runs[0.0, 0], runs[guided]))
