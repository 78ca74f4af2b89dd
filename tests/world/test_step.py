"""The joint-move rules and collision shielding (SPEC §1), batched over cases and agents."""

from __future__ import annotations

import numpy as np
import pytest

from tokf.world import ACTIONS, IDLE, GridMap, joint_move_conflicts, sample_instance, shield
from tokf.world.grid import parse_rows, random_obstacles

UP, LEFT, DOWN, RIGHT = 0, 1, 2, 3

OPEN = parse_rows(["....", "....", "....", "...."])
WALLED = parse_rows(
    [
        "....",
        ".@..",
        "....",
    ]
)


def step1(obstacles, positions, actions, seed: int = 0):
    """One case: returns (new positions N x 2, executed N, shielded N)."""
    result = shield(
        obstacles, np.array([positions]), np.array([actions]), np.random.default_rng(seed)
    )
    assert result.positions.shape == (1, len(positions), 2)
    return result.positions[0].tolist(), result.actions[0].tolist(), result.shielded[0].tolist()


def test_action_table_order() -> None:
    assert ACTIONS.tolist() == [[-1, 0], [0, -1], [1, 0], [0, 1], [0, 0]]
    assert IDLE == 4


def test_free_moves_execute() -> None:
    positions, executed, shielded = step1(OPEN, [[1, 1], [2, 2]], [UP, RIGHT])
    assert positions == [[0, 1], [2, 3]]
    assert executed == [UP, RIGHT]
    assert shielded == [False, False]
    positions, executed, shielded = step1(OPEN, [[1, 1], [2, 2]], [LEFT, DOWN])
    assert positions == [[1, 0], [3, 2]]


@pytest.mark.parametrize(
    ("position", "action"),
    [((0, 0), UP), ((0, 0), LEFT), ((2, 3), DOWN), ((2, 3), RIGHT), ((0, 1), DOWN),
     ((1, 0), RIGHT), ((2, 1), UP), ((1, 2), LEFT)],
)
def test_move_off_map_or_into_obstacle_idles(position, action) -> None:
    positions, executed, shielded = step1(WALLED, [list(position), [2, 3 - position[1]]],
                                          [action, IDLE])
    assert positions[0] == list(position)
    assert executed == [IDLE, IDLE]
    assert shielded == [True, False]


def test_idle_is_never_shielded() -> None:
    _, executed, shielded = step1(OPEN, [[0, 0], [3, 3]], [IDLE, IDLE])
    assert executed == [IDLE, IDLE] and shielded == [False, False]


def test_swap_makes_both_idle() -> None:
    positions, executed, shielded = step1(OPEN, [[1, 1], [1, 2]], [RIGHT, LEFT])
    assert positions == [[1, 1], [1, 2]]
    assert executed == [IDLE, IDLE]
    assert shielded == [True, True]
    # A vertical swap, beside an agent that moves freely.
    positions, _, shielded = step1(OPEN, [[0, 3], [1, 3], [3, 0]], [DOWN, UP, RIGHT])
    assert positions == [[0, 3], [1, 3], [3, 1]]
    assert shielded == [True, True, False]


def test_following_is_allowed() -> None:
    # A at (1,0) moves right into B's cell (1,1) while B moves right to (1,2).
    positions, executed, shielded = step1(OPEN, [[1, 0], [1, 1]], [RIGHT, RIGHT])
    assert positions == [[1, 1], [1, 2]]
    assert executed == [RIGHT, RIGHT] and shielded == [False, False]
    # A train of four along a row.
    positions, _, shielded = step1(OPEN, [[2, 0], [2, 1], [2, 2], [3, 2]], [RIGHT, RIGHT, DOWN,
                                                                            RIGHT])
    assert positions == [[2, 1], [2, 2], [3, 2], [3, 3]]
    assert not any(shielded)


def test_rotation_of_three_and_four_is_allowed() -> None:
    # 2x2 block: (0,0)->(0,1)->(1,1)->(1,0)->(0,0), a 4-cycle.
    positions, _, shielded = step1(OPEN, [[0, 0], [0, 1], [1, 1], [1, 0]], [RIGHT, DOWN, LEFT, UP])
    assert positions == [[0, 1], [1, 1], [1, 0], [0, 0]]
    assert not any(shielded)
    # The grid is bipartite, so a closed cycle of three cells does not exist; three agents
    # rotating around a 2x2 block with its fourth cell empty is the nearest thing:
    # (0,0)->(0,1), (0,1)->(1,1), (1,1)->(1,0); (1,0) is empty.
    positions, _, shielded = step1(OPEN, [[0, 0], [0, 1], [1, 1]], [RIGHT, DOWN, LEFT])
    assert positions == [[0, 1], [1, 1], [1, 0]]
    assert not any(shielded)


def test_two_claimants_of_an_empty_cell_one_wins_each_sometimes() -> None:
    winners = []
    for seed in range(40):
        positions, executed, shielded = step1(OPEN, [[1, 0], [1, 2]], [RIGHT, LEFT], seed)
        moved = [p != q for p, q in zip(positions, [[1, 0], [1, 2]])]
        assert sum(moved) == 1
        winner = moved.index(True)
        assert positions[winner] == [1, 1]
        assert shielded == [not m for m in moved]
        assert executed[1 - winner] == IDLE
        winners.append(winner)
    assert 0 < sum(winners) < 40  # each of them wins sometimes
    # The same seed gives the same winner.
    assert step1(OPEN, [[1, 0], [1, 2]], [RIGHT, LEFT], 7) == step1(
        OPEN, [[1, 0], [1, 2]], [RIGHT, LEFT], 7
    )


def test_four_claimants_of_an_empty_cell() -> None:
    starts = [[0, 1], [1, 0], [2, 1], [1, 2]]
    wins = [0, 0, 0, 0]
    for seed in range(80):
        positions, _, shielded = step1(OPEN, starts, [DOWN, RIGHT, UP, LEFT], seed)
        assert sum(p == [1, 1] for p in positions) == 1
        assert sum(shielded) == 3
        wins[[p == [1, 1] for p in positions].index(True)] += 1
    assert all(w > 0 for w in wins)


def test_claimant_into_a_staying_occupant_idles() -> None:
    # B at (1,1) stays; A moves into it.
    positions, _, shielded = step1(OPEN, [[1, 0], [1, 1]], [RIGHT, IDLE])
    assert positions == [[1, 0], [1, 1]] and shielded == [True, False]
    # Two claimants into a staying occupant: both idle, whatever the seed.
    for seed in range(10):
        positions, _, shielded = step1(OPEN, [[1, 0], [1, 1], [1, 2]], [RIGHT, IDLE, LEFT], seed)
        assert positions == [[1, 0], [1, 1], [1, 2]] and shielded == [True, False, True]


def test_chain_behind_a_blocked_agent_all_idle() -> None:
    # A -> B's cell, B -> C's cell, C -> obstacle at (1,1): all three idle.
    starts = [[0, 3], [0, 2], [0, 1]]
    obstacles = parse_rows(["....", ".@..", "...."])
    positions, executed, shielded = step1(obstacles, starts, [LEFT, LEFT, DOWN])
    assert positions == starts
    assert executed == [IDLE] * 3
    assert shielded == [True, True, True]
    # Same chain, C blocked by the map's edge; plus a D behind A.
    starts = [[3, 3], [3, 2], [3, 1], [3, 0]]
    positions, _, shielded = step1(OPEN, starts[:3] + [[2, 3]], [LEFT, LEFT, DOWN, DOWN])
    assert positions == starts[:3] + [[2, 3]]
    assert shielded == [True, True, True, True]


def test_chain_behind_a_swap_idles() -> None:
    # C and D swap; B follows C, A follows B: everybody idles.
    starts = [[0, 0], [0, 1], [0, 2], [0, 3]]
    positions, _, shielded = step1(OPEN, starts, [RIGHT, RIGHT, RIGHT, LEFT])
    assert positions == starts and all(shielded)


def test_loser_of_a_contest_blocks_its_follower() -> None:
    # A (1,0) and C (1,2) both claim (1,1); B at (2,0) follows A into (1,0) and D at (0,2)
    # follows C into (1,2). Whoever loses, its follower must idle too.
    starts = [[1, 0], [1, 2], [2, 0], [0, 2]]
    actions = [RIGHT, LEFT, UP, DOWN]
    outcomes = set()
    for seed in range(30):
        positions, _, shielded = step1(OPEN, starts, actions, seed)
        outcomes.add(tuple(shielded))
    assert outcomes == {(False, True, False, True), (True, False, True, False)}


def test_shielded_counts_exactly_the_overridden_moves() -> None:
    obstacles = parse_rows(["....", ".@..", "....", "...."])
    starts = [[0, 0], [0, 1], [2, 0], [3, 3], [3, 2], [2, 3]]
    # 0: off map (up); 1: into obstacle (down); 2: idle; 3,4: swap; 5: free move up.
    actions = [UP, DOWN, IDLE, LEFT, RIGHT, UP]
    positions, executed, shielded = step1(obstacles, starts, actions)
    assert shielded == [True, True, False, True, True, False]
    assert executed == [IDLE, IDLE, IDLE, IDLE, IDLE, UP]
    assert positions[5] == [1, 3]


def test_cases_of_a_batch_do_not_interact() -> None:
    # Case 0: an agent idles at (1,1). Case 1: an agent moves into (1,1) -- a different world.
    positions = np.array([[[1, 1], [3, 3]], [[1, 0], [3, 0]]])
    actions = np.array([[IDLE, IDLE], [RIGHT, UP]])
    result = shield(OPEN, positions, actions, np.random.default_rng(0))
    assert result.positions.tolist() == [[[1, 1], [3, 3]], [[1, 1], [2, 0]]]
    assert not result.shielded.any()
    # Per-case maps: the same move is blocked in one case, free in the other.
    maps = np.stack([OPEN, parse_rows(["....", "..@.", "....", "...."])])
    result = shield(maps, positions[[1, 1]], actions[[1, 1]], np.random.default_rng(0))
    assert result.positions[:, 0].tolist() == [[1, 1], [1, 1]]
    maps[1, 1, 1] = True
    result = shield(maps, positions[[1, 1]], actions[[1, 1]], np.random.default_rng(0))
    assert result.positions[:, 0].tolist() == [[1, 1], [1, 0]]
    assert result.shielded[:, 0].tolist() == [False, True]


def test_bad_actions_rejected_and_empty_batch() -> None:
    with pytest.raises(ValueError):
        shield(OPEN, np.array([[[0, 0]]]), np.array([[5]]), np.random.default_rng(0))
    with pytest.raises(ValueError):
        shield(OPEN, np.array([[[0, 0]]]), np.array([[-1]]), np.random.default_rng(0))
    result = shield(OPEN, np.zeros((3, 0, 2), int), np.zeros((3, 0), int), np.random.default_rng(0))
    assert result.positions.shape == (3, 0, 2) and result.shielded.shape == (3, 0)


# --- joint_move_conflicts ------------------------------------------------------------------


def test_joint_move_conflicts_detects_each_rule() -> None:
    obstacles = WALLED
    assert joint_move_conflicts(obstacles, [[0, 0], [0, 1]], [[0, 1], [0, 2]]) == []
    assert any("jumps" in p for p in joint_move_conflicts(obstacles, [[0, 0]], [[0, 2]]))
    assert any("leaves the map" in p for p in joint_move_conflicts(obstacles, [[0, 0]], [[-1, 0]]))
    assert any("obstacle" in p for p in joint_move_conflicts(obstacles, [[0, 1]], [[1, 1]]))
    both = joint_move_conflicts(obstacles, [[0, 0], [0, 2]], [[0, 1], [0, 1]])
    assert any("both end" in p for p in both)
    swap = joint_move_conflicts(obstacles, [[0, 0], [0, 1]], [[0, 1], [0, 0]])
    assert swap == ["agents 0 and 1 swap (0, 0) and (0, 1)"]
    # A 4-cycle is not a swap.
    cycle = joint_move_conflicts(OPEN, [[0, 0], [0, 1], [1, 1], [1, 0]],
                                 [[0, 1], [1, 1], [1, 0], [0, 0]])
    assert cycle == []


# --- properties on random worlds -----------------------------------------------------------


def independent_violations(obstacles: np.ndarray, before: np.ndarray, after: np.ndarray) -> int:
    """A second, set-based check of one case's joint move: the number of broken rules."""
    height, width = obstacles.shape
    count = 0
    step = np.abs(after - before).sum(-1)
    count += int((step > 1).sum())
    inside = (after[:, 0] >= 0) & (after[:, 0] < height) & (after[:, 1] >= 0) & (
        after[:, 1] < width)
    count += int((~inside).sum())
    count += int(obstacles[after[inside, 0], after[inside, 1]].sum())
    ends = [tuple(p) for p in after.tolist()]
    count += len(ends) - len(set(ends))
    moves = {(tuple(a), tuple(b)) for a, b in zip(before.tolist(), after.tolist()) if a != b}
    count += sum((b, a) in moves for a, b in moves)  # each swap counted twice
    return count


def random_batch(batch: int, num_agents: int, size: int, density: float, seed: int):
    rng = np.random.default_rng(seed)
    maps, starts = [], []
    for _ in range(batch):
        grid = GridMap(random_obstacles(size, size, density, rng))
        maps.append(grid.obstacles)
        starts.append(sample_instance(grid, num_agents, rng).starts)
    return np.stack(maps), np.stack(starts), rng


@pytest.mark.parametrize(("num_agents", "size", "density"), [(64, 16, 0.1), (120, 12, 0.05)])
def test_random_shielded_steps_are_valid(num_agents: int, size: int, density: float) -> None:
    batch, steps = 8, 200
    maps, positions, rng = random_batch(batch, num_agents, size, density, seed=num_agents)
    shield_rng = np.random.default_rng(1)
    total_shielded = 0
    for _ in range(steps):
        actions = rng.integers(0, 5, size=(batch, num_agents))
        result = shield(maps, positions, actions, shield_rng)
        new = result.positions
        # Executed actions are the requested ones or idle, and they explain the new positions.
        assert ((result.actions == actions) | (result.actions == IDLE)).all()
        assert np.array_equal(new, positions + ACTIONS[result.actions])
        assert np.array_equal(result.shielded, (actions != IDLE) & (result.actions == IDLE))
        total_shielded += int(result.shielded.sum())
        for b in range(batch):
            assert joint_move_conflicts(maps[b], positions[b], new[b]) == []
            assert independent_violations(maps[b], positions[b], new[b]) == 0
            # No needless shielding: an overridden move's target is off the map, blocked, or
            # taken by some agent after the step (a swap partner, a staying occupant, a winner).
            targets = positions[b] + ACTIONS[actions[b]]
            taken = {tuple(p) for p in new[b].tolist()}
            for agent in np.flatnonzero(result.shielded[b]):
                r, c = targets[agent]
                assert (not (0 <= r < size and 0 <= c < size) or maps[b, r, c]
                        or (r, c) in taken), (b, agent)
        positions = new
    assert total_shielded > 0  # the test saw conflicts to resolve


def test_independent_check_can_fail() -> None:
    before = np.array([[0, 0], [0, 1], [2, 2]])
    assert independent_violations(OPEN, before, np.array([[0, 1], [0, 0], [2, 2]])) == 2
    assert independent_violations(OPEN, before, np.array([[0, 1], [0, 1], [2, 2]])) == 1
    assert independent_violations(WALLED, before[:1], np.array([[1, 1]])) == 2  # jump + obstacle
    assert independent_violations(OPEN, before[:1], np.array([[0, -1]])) == 1


def test_batched_equals_stepping_alone_without_contests() -> None:
    """The rng only breaks ties between claimants of one cell; without such ties a case's
    result is a function of that case alone, whatever else is in the batch."""
    batch, num_agents, size = 64, 12, 10
    maps, positions, rng = random_batch(batch, num_agents, size, 0.1, seed=5)
    compared = contested_cases = 0
    for _ in range(20):
        actions = rng.integers(0, 5, size=(batch, num_agents))
        together = shield(maps, positions, actions, np.random.default_rng(0))
        targets = positions + ACTIONS[actions]
        for b in range(batch):
            movers = [tuple(t) for t, a in zip(targets[b].tolist(), actions[b]) if a != IDLE]
            if len(movers) != len(set(movers)):
                contested_cases += 1
                continue
            alone = shield(maps[b], positions[b : b + 1], actions[b : b + 1],
                           np.random.default_rng(123))
            assert np.array_equal(alone.positions[0], together.positions[b])
            assert np.array_equal(alone.actions[0], together.actions[b])
            assert np.array_equal(alone.shielded[0], together.shielded[b])
            compared += 1
        positions = together.positions
    assert compared > 100 and contested_cases > 10  # both kinds of case occurred


def test_shield_is_seeded() -> None:
    maps, positions, rng = random_batch(4, 40, 10, 0.1, seed=2)
    actions = rng.integers(0, 5, size=(4, 40))
    a = shield(maps, positions, actions, np.random.default_rng(11))
    b = shield(maps, positions, actions, np.random.default_rng(11))
    assert np.array_equal(a.positions, b.positions)
    outcomes = {
        shield(maps, positions, actions, np.random.default_rng(s)).positions.tobytes()
        for s in range(10)
    }
    assert len(outcomes) > 1  # 40 agents on 10x10: some cell is contested
