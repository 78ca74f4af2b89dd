"""Joint plans as per-agent paths: padding, trimming, arrival times, validity check."""

from __future__ import annotations

import numpy as np

from tokf.world import arrival_times, check_paths, pad_paths, trim_paths
from tokf.world.grid import parse_rows

OBSTACLES = parse_rows(
    [
        ".....",
        ".@...",
        ".....",
    ]
)


def test_pad_paths_known_answer() -> None:
    paths = [np.array([[0, 0], [0, 1], [0, 2]]), np.array([[2, 0]]), [[1, 0], [2, 0]]]
    joint = pad_paths(paths)
    assert joint.shape == (3, 3, 2)
    assert joint.dtype == np.int64
    assert joint[:, 0].tolist() == [[0, 0], [0, 1], [0, 2]]
    assert joint[:, 1].tolist() == [[2, 0]] * 3  # a path that ends early stays put
    assert joint[:, 2].tolist() == [[1, 0], [2, 0], [2, 0]]
    longer = pad_paths(paths, length=5)
    assert longer.shape == (5, 3, 2) and longer[4, 0].tolist() == [0, 2]
    shorter = pad_paths(paths, length=2)
    assert shorter[:, 0].tolist() == [[0, 0], [0, 1]]


def test_arrival_times_known_answers() -> None:
    goals = np.array([[0, 2], [1, 1], [2, 2], [5, 5]])
    positions = np.array(
        [
            # agent 0 arrives at t=2; 1 is on its goal from t=0; 2 arrives at t=1, leaves at
            # t=2, returns at t=4; 3 never arrives.
            [[0, 0], [1, 1], [2, 1], [0, 0]],
            [[0, 1], [1, 1], [2, 2], [0, 0]],
            [[0, 2], [1, 1], [2, 3], [0, 0]],
            [[0, 2], [1, 1], [2, 3], [0, 0]],
            [[0, 2], [1, 1], [2, 2], [0, 0]],
        ]
    )
    assert arrival_times(positions, goals).tolist() == [2, 0, 4, -1]
    # Leaving the goal at the very end: not on it any more.
    left = np.concatenate([positions, [[[0, 2], [1, 0], [2, 2], [0, 0]]]])
    assert arrival_times(left, goals).tolist() == [2, -1, 4, -1]
    # Sum of arrival times of the arrived agents is the flowtime.
    assert int(arrival_times(positions[:, :3], goals[:3]).sum()) == 6


def test_trim_paths_known_answer() -> None:
    goals = np.array([[0, 2], [1, 1], [2, 2], [5, 5]])
    positions = np.array(
        [
            [[0, 0], [1, 1], [2, 1], [0, 0]],
            [[0, 1], [1, 1], [2, 2], [0, 1]],
            [[0, 2], [1, 1], [2, 3], [0, 2]],
            [[0, 2], [1, 1], [2, 2], [0, 3]],
        ]
    )
    paths = trim_paths(positions, goals)
    assert [p.tolist() for p in paths] == [
        [[0, 0], [0, 1], [0, 2]],
        [[1, 1]],
        [[2, 1], [2, 2], [2, 3], [2, 2]],  # it left and came back: its last arrival counts
        [[0, 0], [0, 1], [0, 2], [0, 3]],  # never arrived: the whole path
    ]
    # Trimming and padding again gives back the positions.
    assert np.array_equal(pad_paths(paths, length=4), positions)


VALID = [
    [[0, 0], [0, 1], [0, 2]],
    [[0, 1], [0, 2], [0, 3]],  # agent 0 follows agent 1
    [[2, 1], [2, 2]],  # ends early and waits at (2, 2)
]
STARTS = np.array([[0, 0], [0, 1], [2, 1]])
GOALS = np.array([[0, 2], [0, 3], [2, 2]])


def test_check_paths_accepts_a_valid_plan() -> None:
    assert check_paths(OBSTACLES, STARTS, GOALS, [np.array(p) for p in VALID]) == []
    assert check_paths(OBSTACLES, STARTS, None, VALID) == []
    single = [[[0, 0]], [[0, 1]], [[2, 1]]]
    assert check_paths(OBSTACLES, STARTS, STARTS, single) == []


def only(problems: list[str], words: str) -> None:
    assert problems, "expected a violation"
    assert any(words in p for p in problems), problems


def test_check_paths_vertex_conflict() -> None:
    paths = [[[0, 0], [1, 0], [2, 0]], [[2, 1], [2, 0], [2, 0]]]
    problems = check_paths(OBSTACLES, [[0, 0], [2, 1]], None, paths)
    only(problems, "both end in (2, 0)")
    assert problems[0].startswith("step 1->2:")
    # Against an agent that finished early and waits on its goal.
    paths = [[[2, 2]], [[2, 4], [2, 3], [2, 2]]]
    only(check_paths(OBSTACLES, [[2, 2], [2, 4]], None, paths), "both end in (2, 2)")
    # Two agents starting on one cell.
    only(check_paths(OBSTACLES, [[0, 0], [0, 0]], None, [[[0, 0]], [[0, 0]]]), "both end")


def test_check_paths_swap() -> None:
    paths = [[[0, 2], [0, 3]], [[0, 3], [0, 2]]]
    only(check_paths(OBSTACLES, [[0, 2], [0, 3]], None, paths), "swap")


def test_check_paths_obstacle_and_off_map() -> None:
    only(check_paths(OBSTACLES, [[0, 1]], None, [[[0, 1], [1, 1]]]), "obstacle at (1, 1)")
    only(check_paths(OBSTACLES, [[0, 1]], None, [[[0, 1], [-1, 1]]]), "leaves the map")
    only(check_paths(OBSTACLES, [[1, 1]], None, [[[1, 1]]]), "obstacle")


def test_check_paths_jump() -> None:
    only(check_paths(OBSTACLES, [[0, 0]], None, [[[0, 0], [0, 2]]]), "jumps")
    only(check_paths(OBSTACLES, [[0, 0]], None, [[[0, 0], [1, 0], [2, 1]]]), "jumps")


def test_check_paths_wrong_start_and_end() -> None:
    only(check_paths(OBSTACLES, STARTS, GOALS, [VALID[0], VALID[1], [[2, 0], [2, 1]]]),
         "agent 2's path starts at")
    only(check_paths(OBSTACLES, STARTS, GOALS, [VALID[0], VALID[1], [[2, 1]]]),
         "agent 2's path ends at")
    only(check_paths(OBSTACLES, STARTS, GOALS, VALID[:2]), "2 paths for 3 agents")
    only(check_paths(OBSTACLES, STARTS, GOALS, [VALID[0], VALID[1], []]), "empty path")
