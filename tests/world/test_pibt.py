"""PIBT as a shield: valid joint moves by construction, priority inheritance, backtracking."""

from __future__ import annotations

import numpy as np
import pytest

from tokf.world import ACTIONS, IDLE, GridMap, joint_move_conflicts, sample_instance
from tokf.world.pibt import initial_priorities, pibt_moves, update_priorities

UP, LEFT, DOWN, RIGHT = 0, 1, 2, 3


def ranking(*first: int) -> list[int]:
    """A ranking starting with ``first``, the other actions after in index order."""
    return [*first, *[a for a in range(5) if a not in first]]


def decide(rows: list[str], positions, rankings, priorities) -> np.ndarray:
    obstacles = GridMap.from_rows(rows).obstacles[None]
    return pibt_moves(
        obstacles,
        np.array([positions]),
        np.array([rankings]),
        np.array([priorities], dtype=float),
    )[0]


def test_push_goes_to_the_occupant_which_cannot_swap_back() -> None:
    # A corridor: A (priority) wants right into B; B wants left into A. A swap is forbidden,
    # so B inherits A's priority and gets out of the way to the right.
    actions = decide(["...."], [(0, 1), (0, 2)], [ranking(RIGHT), ranking(LEFT)], [2.0, 1.0])
    assert actions.tolist() == [RIGHT, RIGHT]


def test_backtracking_when_the_pushed_agent_is_stuck() -> None:
    # B sits in a dead end (walls around, A behind it): pushed, it cannot move, so it stays and
    # A falls back to its next choice (down).
    rows = ["#.#", "...", "..."]
    actions = decide(rows, [(1, 1), (0, 1)], [ranking(UP, DOWN), ranking(IDLE)], [5.0, 0.1])
    assert actions.tolist() == [DOWN, IDLE]


def test_higher_priority_wins_a_contested_cell() -> None:
    # Both want the centre of a 3-wide corridor; the higher priority gets it.
    actions = decide(["..."], [(0, 0), (0, 2)], [ranking(RIGHT), ranking(LEFT)], [1.0, 3.0])
    assert actions.tolist()[1] == LEFT and actions.tolist()[0] != RIGHT


def test_following_is_allowed() -> None:
    actions = decide(["...."], [(0, 0), (0, 1)], [ranking(RIGHT), ranking(RIGHT)], [2.0, 1.0])
    assert actions.tolist() == [RIGHT, RIGHT]


@pytest.mark.parametrize("agents", [10, 40, 120])
def test_every_joint_move_is_valid_for_any_rankings(agents: int) -> None:
    rng = np.random.default_rng(agents)
    maps, positions = [], []
    for _ in range(8):
        grid = GridMap.random(20, 20, 0.15, rng)
        maps.append(grid.obstacles)
        positions.append(sample_instance(grid, agents, rng).starts)
    maps, positions = np.stack(maps), np.stack(positions)
    priorities = rng.random((8, agents))
    for _ in range(30):
        rankings = np.argsort(rng.random((8, agents, 5)), axis=-1)  # arbitrary preferences
        actions = pibt_moves(maps, positions, rankings, priorities)
        after = positions + ACTIONS[actions]
        for case in range(8):
            assert joint_move_conflicts(maps[case], positions[case], after[case]) == []
        positions = after


def test_priority_clock() -> None:
    rngs = [np.random.default_rng(0), np.random.default_rng(1)]
    epsilon = initial_priorities(4, rngs)
    assert sorted(epsilon[0].tolist()) == [0, 0.25, 0.5, 0.75]  # unique tie-breaks in [0, 1)
    on_goal = np.array([[True, False, False, True], [False] * 4])
    after = update_priorities(epsilon, epsilon, on_goal)
    assert np.allclose(after, np.where(on_goal, epsilon, epsilon + 1))
    again = update_priorities(after, epsilon, np.zeros_like(on_goal))
    assert np.allclose(again[1], epsilon[1] + 2)


def test_swap_guides_read_the_bfs_distances_searched_or_not() -> None:
    from tokf.world.fields import GoalFields
    from tokf.world.grid import distance_fields
    from tokf.world.pibt import swap_guides

    rng = np.random.default_rng(3)
    grid = GridMap.random(9, 11, 0.25, rng)
    goals = sample_instance(grid, 4, rng).goals[None]
    obstacles = grid.obstacles[None]
    plain = swap_guides(GoalFields(obstacles, goals))[0]  # nothing searched: reads search
    bfs = distance_fields(obstacles, goals)[0].reshape(4, -1)
    for agent in range(4):
        for cell in np.flatnonzero(bfs[agent] >= 0).tolist():
            assert plain.to_goal(agent, cell) == bfs[agent, cell]
    searched = GoalFields(obstacles, goals)
    searched.fields()  # every box spans the map already
    held = swap_guides(searched)[0]
    assert held.goals == plain.goals and held.free == plain.free
    for agent in range(4):
        for cell in range(9 * 11):
            assert held.to_goal(agent, cell) == plain.to_goal(agent, cell)
    # Blocked cells read a large distance (never "closer"), whatever the fields said there.
    blocked = int(np.flatnonzero(grid.obstacles.ravel())[0])
    assert plain.to_goal(0, blocked) > 9 * 11
