"""Turning robots (LoRR's MAPF_T): each rule, the referee against the vectorized check, moves as
turning actions, the state distance, and PIBT's turning robots on a small floor."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from tokf.world.grid import ACTIONS, IDLE, GridMap
from tokf.world.turning import (
    CLOCKWISE,
    COUNTER,
    EAST,
    FORWARD,
    HEADING_MOVES,
    HEADINGS,
    MOVE_HEADINGS,
    NORTH,
    SOUTH,
    WAIT,
    WEST,
    invalid_robots,
    turning_actions,
    turning_conflicts,
    turning_distances,
    turning_moves,
    turning_step,
)

OPEN = GridMap.from_rows(["....", "....", "..@.", "...."]).obstacles


def test_headings_are_the_worlds_moves():
    assert (ACTIONS[HEADING_MOVES] == HEADINGS).all()
    assert (MOVE_HEADINGS[HEADING_MOVES] == np.arange(4)).all()


def test_each_action():
    positions = np.array([[1, 1]] * 4)
    orientations = np.array([EAST, SOUTH, NORTH, WEST])
    actions = np.array([FORWARD, CLOCKWISE, COUNTER, WAIT])
    moved, turned = turning_step(positions, orientations, actions)
    assert moved.tolist() == [[1, 2], [1, 1], [1, 1], [1, 1]]
    assert turned.tolist() == [EAST, WEST, WEST, WEST]
    # turning wraps around, and forward follows the orientation
    _, turned = turning_step(
        np.array([[0, 0], [0, 1]]), np.array([NORTH, EAST]), np.array([CLOCKWISE, COUNTER])
    )
    assert turned.tolist() == [EAST, NORTH]
    moved, _ = turning_step(np.array([[1, 1]] * 4), np.arange(4), np.full(4, FORWARD))
    assert moved.tolist() == [[1, 2], [2, 1], [1, 0], [0, 1]]


@pytest.mark.parametrize(
    "positions, orientations, actions, broken",
    [
        ([[1, 1], [1, 2]], [EAST, EAST], [FORWARD, FORWARD], []),  # following is allowed
        ([[1, 1], [1, 2]], [EAST, WEST], [FORWARD, FORWARD], [0, 1]),  # a swap
        ([[1, 0], [1, 2]], [EAST, WEST], [FORWARD, FORWARD], [0, 1]),  # a vertex conflict
        ([[1, 1], [1, 2]], [EAST, EAST], [FORWARD, WAIT], [0, 1]),  # into a robot that stays
        ([[0, 0], [3, 3]], [NORTH, EAST], [FORWARD, FORWARD], [0, 1]),  # off the map, both
        ([[1, 2], [0, 0]], [SOUTH, EAST], [FORWARD, CLOCKWISE], [0]),  # into the obstacle
        ([[1, 1], [1, 2]], [EAST, EAST], [CLOCKWISE, COUNTER], []),  # turns keep the cell
    ],
)
def test_rules(positions, orientations, actions, broken):
    args = (OPEN, np.array(positions), np.array(orientations), np.array(actions))
    assert np.flatnonzero(invalid_robots(*args)).tolist() == broken
    assert bool(turning_conflicts(*args)) == bool(broken)


def test_vectorized_check_agrees_with_the_referee():
    rng = np.random.default_rng(0)
    grid = GridMap.random(6, 6, 0.2, rng)
    free = np.argwhere(~grid.obstacles)
    for _ in range(300):
        positions = free[rng.choice(len(free), 8, replace=False)]
        orientations = rng.integers(0, 4, 8)
        actions = rng.choice([FORWARD, FORWARD, FORWARD, CLOCKWISE, WAIT], 8)
        vectorized = invalid_robots(grid.obstacles, positions, orientations, actions).any()
        assert vectorized == bool(
            turning_conflicts(grid.obstacles, positions, orientations, actions)
        )


def test_moves_as_turning_actions():
    up, left, down, right = 0, 1, 2, 3
    facing_east = np.full(5, EAST)
    actions = turning_moves(facing_east, np.array([right, up, down, left, IDLE]))
    assert actions.tolist() == [FORWARD, COUNTER, CLOCKWISE, CLOCKWISE, WAIT]


def test_a_robot_behind_one_that_turns_waits():
    # Three robots in a row heading east; the first must turn to go north: none moves into a
    # cell that stays held, and the result is valid.
    positions = np.array([[[1, 0], [1, 1], [1, 2]]])
    orientations = np.full((1, 3), EAST)
    up, right = 0, 3
    moves = np.array([[right, right, up]])
    actions = turning_actions(positions, orientations, moves, moves)
    assert actions.tolist() == [[WAIT, WAIT, COUNTER]]
    # a free row: all three move on
    actions = turning_actions(
        positions, orientations, np.full((1, 3), right), np.full((1, 3), right)
    )
    assert actions.tolist() == [[FORWARD] * 3]
    # a robot that stays turns towards what it wanted
    actions = turning_actions(
        positions[:, :1], orientations[:, :1], np.array([[IDLE]]), np.array([[up]])
    )
    assert actions.tolist() == [[COUNTER]]


def exact_turning_distances(obstacles: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """H x W x 4 steps from each (cell, orientation) to the goal, any orientation there (BFS
    over states, backwards from the goal)."""
    height, width = obstacles.shape
    far = 10**6
    dist = np.full((height, width, 4), far)
    queue = deque()
    for o in range(4):
        dist[goal][o] = 0
        queue.append((*goal, o))
    while queue:
        r, c, o = queue.popleft()
        d = dist[r, c, o]
        predecessors = [(r, c, (o - 1) % 4), (r, c, (o + 1) % 4)]
        pr, pc = r - HEADINGS[o][0], c - HEADINGS[o][1]
        if 0 <= pr < height and 0 <= pc < width and not obstacles[pr, pc]:
            predecessors.append((pr, pc, o))
        for state in predecessors:
            if dist[state] > d + 1:
                dist[state] = d + 1
                queue.append(state)
    return dist


def test_state_distance_is_a_lower_bound_exact_on_straight_ways():
    rng = np.random.default_rng(1)
    grid = GridMap.random(8, 8, 0.15, rng)
    free = [tuple(cell) for cell in np.argwhere(grid.largest_component())]
    goal = free[len(free) // 2]
    exact = exact_turning_distances(grid.obstacles, goal)
    cells = grid.distance_from(goal)
    far = 10**6
    padded = np.pad(np.where(cells < 0, far, cells), 1, constant_values=far)
    for r, c in free:
        around = np.array([padded[r + 1 + dr, c + 1 + dc] for dr, dc in HEADINGS.tolist()])
        estimate = turning_distances(np.array(cells[r, c]), around, np.arange(4))
        assert (estimate <= exact[r, c]).all()
    # a robot in line with its goal, facing it: exact
    row = ["......"]
    line = GridMap.from_rows(row).obstacles
    exact = exact_turning_distances(line, (0, 5))
    estimate = turning_distances(np.array(5), np.array([4, far, far, far]), np.arange(4))
    assert estimate.tolist() == [5, 6, 7, 6] == exact[0, 0].tolist()


def test_pibt_drives_turning_robots_validly_and_home():
    from tokf.rollout.pibt import PibtPolicy
    from tokf.world.lifelong import TaskStream

    rng = np.random.default_rng(2)
    grid = GridMap.random(8, 8, 0.1, rng)
    free = np.argwhere(grid.largest_component())
    positions = free[rng.choice(len(free), 10, replace=False)][None]
    orientations = np.zeros((1, 10), dtype=np.int64)
    tasks = TaskStream.round_robin(free[rng.choice(len(free), 40)], 10)
    policy = PibtPolicy()
    policy.reset(grid.obstacles, tasks.reset())
    reached = 0
    for _ in range(150):
        actions = policy.act(positions, tasks.goals, orientations)[0]
        problems = turning_conflicts(grid.obstacles, positions[0], orientations[0], actions)
        assert not problems
        moved, turned = turning_step(positions[0], orientations[0], actions)
        positions, orientations = moved[None], turned[None]
        reached += int(tasks.update(positions).sum())
    assert reached > 40  # every robot finishes tasks, turning as it goes


def test_the_plan_checker_names_each_broken_rule():
    from tokf.world.paths import check_turning_actions

    starts = np.array([[1, 0], [1, 3]])  # facing east, towards each other
    plan = np.array([[FORWARD, CLOCKWISE], [FORWARD, CLOCKWISE], [FORWARD, FORWARD]])
    # robot 1 turns south, then west; robot 0 moves on: at the third step the two swap cells
    problems = check_turning_actions(OPEN, starts, plan)
    assert problems == ["step 2->3: agents 0 and 1 swap (1, 2) and (1, 3)"]
    assert check_turning_actions(OPEN, starts, plan[:2]) == []


def test_a_policy_without_turning_says_so():
    from tokf.rollout.orca import OrcaPolicy

    policy = OrcaPolicy()
    policy.reset(OPEN, np.array([[0, 0]]))
    with pytest.raises(ValueError, match="does not plan for turning robots"):
        policy.act(np.array([[1, 1]]), None, np.array([EAST]))
