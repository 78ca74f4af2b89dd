import numpy as np
import pytest

from tokf.world import GridMap
from tokf.world.fields import GoalFields
from tokf.world.grid import FAR, distance_fields
from tokf.world.observe import cost_to_go_window


@pytest.fixture
def case():
    rng = np.random.default_rng(7)
    obstacles = np.stack([GridMap.random(12, 15, 0.2, rng).obstacles for _ in range(3)])
    goals = np.stack([np.argwhere(~o)[rng.choice((~o).sum(), 6, replace=False)] for o in obstacles])
    goals[1, 4] = goals[1, 2]  # two robots of one case share a goal
    return obstacles, goals, rng


@pytest.mark.parametrize("pad", [1, 3, 5])
def test_the_fields_are_the_bfs_fields_at_any_padding(case, pad) -> None:
    obstacles, goals, _ = case
    fields = GoalFields(obstacles, goals, pad=pad)
    assert (fields.fields() == distance_fields(obstacles, goals, pad=pad)).all()
    assert (fields.fields(far=FAR) == distance_fields(obstacles, goals, pad=pad, far=FAR)).all()
    assert fields.dtype == np.uint16 and fields.searched == 17  # 18 robots, one goal shared
    assert fields.slot[1, 4] == fields.slot[1, 2]


def test_reads_equal_indexing_the_full_fields(case) -> None:
    obstacles, goals, rng = case
    fields = GoalFields(obstacles, goals, pad=5)
    full = distance_fields(obstacles, goals, pad=5)
    positions = np.stack(
        [np.argwhere(~o)[rng.choice((~o).sum(), 6, replace=False)] for o in obstacles]
    )
    rows = positions[..., 0, None] + np.array([-1, 0, 1, 0, 0])
    cols = positions[..., 1, None] + np.array([0, -1, 0, 1, 0])
    case_index, robot = np.arange(3)[:, None, None], np.arange(6)[None, :, None]
    expected = full[case_index, robot, rows + 5, cols + 5]
    assert (fields.at(rows, cols) == expected).all()
    windows = cost_to_go_window(distance_fields(obstacles, goals, pad=4), positions, 4, True)
    assert (cost_to_go_window(fields, positions, 4) == windows).all()
    with pytest.raises(ValueError, match="padded by 6"):
        fields.windows(positions, 6)


def test_new_goals_search_only_goals_the_store_does_not_hold(case) -> None:
    obstacles, goals, _ = case
    fields = GoalFields(obstacles, goals, pad=1, spare=4)
    first = fields.searched
    changed = np.zeros(goals.shape[:2], dtype=bool)
    changed[0, 0] = changed[2, 3] = True
    moved = goals.copy()
    moved[0, 0] = goals[0, 1]  # a goal another robot of the case has: shared, no search
    moved[2, 3] = np.argwhere(~obstacles[2])[0]
    fields.retarget(moved, changed)
    assert fields.searched == first + (0 if (moved[2, 3] == goals[2]).all(-1).any() else 1)
    assert (fields.fields() == distance_fields(obstacles, moved, pad=1)).all()
    fields.retarget(goals, changed)  # back to the old goals: still cached, no search
    searched = fields.searched
    assert (fields.fields() == distance_fields(obstacles, goals, pad=1)).all()
    assert searched == fields.searched
    assert len(fields.table) <= 17 + 4 + 1


def test_keep_goes_on_with_the_given_cases(case) -> None:
    obstacles, goals, _ = case
    fields = GoalFields(obstacles, goals, pad=2)
    fields.keep(np.array([2, 1]))
    assert (fields.fields() == distance_fields(obstacles[[2, 1]], goals[[2, 1]], pad=2)).all()
    assert len(fields.table) == 11
    changed = np.zeros((2, 6), dtype=bool)
    changed[1, 2] = True  # the shared goal of (old) case 1: its partner keeps it
    moved = goals[[2, 1]].copy()
    moved[1, 2] = moved[0, 0]
    fields.retarget(moved, changed)
    assert (fields.fields() == distance_fields(obstacles[[2, 1]], moved, pad=2)).all()


def test_a_map_with_many_free_cells_gets_wider_distances() -> None:
    obstacles = np.zeros((1, 260, 260), dtype=bool)  # 67,600 free cells: beyond uint16
    fields = GoalFields(obstacles, np.array([[[0, 0]]]), pad=1)
    assert fields.dtype == np.int32
    assert fields.at(np.array([[[259]]]), np.array([[[259]]]))[0, 0, 0] == 518
