"""Lifelong world: task streams (given, cycled; generated as POGEMA does), the goal-update rule,
throughput, and swap guides retargeted to new goals."""

from __future__ import annotations

import numpy as np
import pytest

from tokf.world import GridMap
from tokf.world.fields import GoalFields
from tokf.world.lifelong import TaskStream, component_labels, replay_tasks, throughput
from tokf.world.pibt import swap_guides

# Two components: the 2x2 room at the bottom left is walled off from the rest.
MAP = """
..#.....
..#.##..
....#...
###.#.##
..#.....
..#..#..
"""


def test_given_sequences_come_in_order_and_cycle() -> None:
    tasks = TaskStream.from_sequences([[[[0, 1], [0, 3]], [[2, 2]]]])
    assert tasks.reset().tolist() == [[[0, 1], [2, 2]]]
    # Robot 0 arrives at (0, 1), later at (0, 3), then at (0, 1) again; robot 1 twice at (2, 2).
    arrived = tasks.update(np.array([[[0, 1], [2, 2]]]))
    assert arrived.tolist() == [[True, True]]
    assert tasks.goals.tolist() == [[[0, 3], [2, 2]]]
    tasks.update(np.array([[[0, 3], [1, 1]]]))
    assert tasks.goals.tolist() == [[[0, 1], [2, 2]]]  # cycled, as POGEMA does
    assert tasks.reset().tolist() == [[[0, 1], [2, 2]]]  # a reset restarts the streams


def test_a_robot_counts_only_after_a_move_and_a_repeated_goal_counts_again() -> None:
    # Robot 0 starts on its goal and stays: it counts at step 1 (checked after each move),
    # and the next goal on the same cell counts at step 2.
    tasks = TaskStream.from_sequences([[[[0, 0], [0, 0], [0, 2]]]])
    trajectory = np.array([[[[0, 0]]], [[[0, 0]]], [[[0, 0]]], [[[0, 1]]], [[[0, 2]]]])
    goals, arrived = replay_tasks(tasks, trajectory)
    assert arrived[:, 0, 0].tolist() == [True, True, False, True]
    assert goals[:, 0, 0].tolist() == [[0, 0], [0, 0], [0, 2], [0, 2], [0, 0]]
    assert throughput(arrived.sum(0), max_episode_steps=4).tolist() == [0.75]


def test_throughput_is_goals_reached_over_episode_steps() -> None:
    reached = np.array([[3, 0, 1], [0, 0, 0]])
    assert throughput(reached, 8).tolist() == [0.5, 0.0]
    assert throughput(reached[0], 8) == 0.5


def test_generated_goals_are_free_in_the_robots_component_and_never_its_cell() -> None:
    obstacles = GridMap.from_rows(MAP).obstacles
    labels = component_labels(obstacles)
    assert len(np.unique(labels[labels >= 0])) == 2
    starts = np.array([[[1, 6], [4, 0], [2, 3]]])  # robot 1 is in the walled-off room
    tasks = TaskStream.generated(obstacles[None], starts, seed=3)
    tasks.reset()
    for _ in range(200):  # every robot arrives at every step: a new goal from its goal
        here = tasks.goals.copy()
        tasks.update(here)
        for robot in range(3):
            goal, cell = tasks.goals[0, robot], here[0, robot]
            assert not obstacles[goal[0], goal[1]]
            assert labels[goal[0], goal[1]] == labels[cell[0], cell[1]]
            assert goal.tolist() != cell.tolist()
    room = {(4, 0), (4, 1), (5, 0), (5, 1)}
    assert tuple(tasks.goals[0, 1]) in room


def test_generated_goals_are_pogema_1_4_0s() -> None:
    # POGEMA 1.4.0, this map, num_agents=3, seed=7 (its first targets), each robot given a
    # new target from its last six times (PogemaLifeLong._generate_new_target), recorded.
    pogema = [
        [[2, 1], [5, 6], [0, 4]],
        [[1, 0], [2, 0], [1, 3]],
        [[0, 0], [3, 5], [0, 7]],
        [[4, 4], [1, 7], [1, 3]],
        [[5, 3], [1, 0], [0, 4]],
        [[2, 7], [2, 0], [4, 7]],
    ]
    obstacles = GridMap.from_rows(MAP).obstacles
    tasks = TaskStream.generated(obstacles, np.array([[[1, 6], [0, 5], [1, 3]]]), seed=7)
    tasks.reset()
    goals = []
    for _ in pogema:
        tasks.update(tasks.goals.copy())
        goals.append(tasks.goals[0].tolist())
    assert goals == pogema


def test_a_batch_of_streams_equals_each_case_alone() -> None:
    rng = np.random.default_rng(0)
    maps = np.stack([GridMap.random(9, 9, 0.2, rng).obstacles for _ in range(3)])
    free = [np.argwhere(~m) for m in maps]
    first = np.stack([cells[rng.choice(len(cells), 4, replace=False)] for cells in free])
    batch = TaskStream.generated(maps, first, seed=[0, 1, 2])
    alone = [TaskStream.generated(maps[b : b + 1], first[b : b + 1], seed=b) for b in range(3)]
    batch.reset()
    for stream in alone:
        stream.reset()
    for _ in range(30):
        arrive = rng.random((3, 4)) < 0.5  # some robots stand on their goals
        positions = np.where(arrive[..., None], batch.goals, -1)
        batch.update(positions)
        for b, stream in enumerate(alone):
            stream.update(positions[b : b + 1])
            assert (stream.goals[0] == batch.goals[b]).all()


@pytest.mark.parametrize("kind", ["given", "generated"])
def test_upcoming_goals_are_the_ones_update_gives_and_do_not_advance_the_stream(kind) -> None:
    obstacles = np.stack([GridMap.from_rows(MAP).obstacles] * 2)
    first = np.array([[[0, 0], [5, 7], [1, 1]], [[0, 7], [2, 3], [4, 0]]])
    if kind == "given":
        rng = np.random.default_rng(0)
        tasks = TaskStream.from_sequences(rng.integers(0, 2, (2, 3, 3, 2)))
    else:
        tasks = TaskStream.generated(obstacles, first, seed=[3, 4])
    tasks.reset()
    announced = tasks.upcoming(1, 5)
    assert announced.shape == (3, 5, 2)
    assert np.array_equal(tasks.upcoming(1, 5), announced)  # asking twice changes nothing
    given = []
    for _ in range(5):
        tasks.update(tasks.goals.copy())  # every robot arrives
        given.append(tasks.goals[1].copy())
    assert np.array_equal(np.stack(given, 1), announced)


def test_a_robot_alone_in_its_component_gets_a_clear_error() -> None:
    obstacles = GridMap.from_rows(".#.\n##.\n...").obstacles
    tasks = TaskStream.generated(obstacles, np.array([[[0, 0]]]))
    with pytest.raises(ValueError, match="one cell"):
        tasks.update(np.array([[[0, 0]]]))


def test_sequences_need_a_goal_for_every_robot() -> None:
    with pytest.raises(ValueError, match="no goal"):
        TaskStream.from_sequences([[[[0, 0]], []]])


def test_a_retargeted_swap_guide_equals_a_fresh_one() -> None:
    rng = np.random.default_rng(4)
    obstacles = GridMap.random(10, 10, 0.2, rng).obstacles[None]
    cells = np.argwhere(~obstacles[0])
    goals = cells[rng.choice(len(cells), 5, replace=False)][None]
    new_goals = goals.copy()
    new_goals[0, [1, 3]] = cells[rng.choice(len(cells), 2, replace=False)]
    fields = GoalFields(obstacles, goals)
    (guide,) = swap_guides(fields)
    changed = np.zeros((1, 5), dtype=bool)
    changed[0, [1, 3]] = True
    fields.retarget(new_goals, changed)
    guide.refresh(0)
    (expected,) = swap_guides(GoalFields(obstacles, new_goals))
    assert guide.goals == expected.goals
    assert all(
        guide.to_goal(agent, cell) == expected.to_goal(agent, cell)
        for agent in range(5)
        for cell in range(100)
    )
