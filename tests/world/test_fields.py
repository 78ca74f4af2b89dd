import numpy as np
import pytest

from tokf.world import GridMap
from tokf.world.fields import GoalFields
from tokf.world.grid import FAR, distance_fields, maze_obstacles, random_obstacles
from tokf.world.observe import cost_to_go_window


@pytest.fixture
def case():
    rng = np.random.default_rng(7)
    obstacles = np.stack([GridMap.random(12, 15, 0.2, rng).obstacles for _ in range(3)])
    goals = np.stack([np.argwhere(~o)[rng.choice((~o).sum(), 6, replace=False)] for o in obstacles])
    goals[1, 4] = goals[1, 2]  # two robots of one case share a goal
    return obstacles, goals, rng


def free_cells(obstacles: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    cells = [np.argwhere(~grid) for grid in obstacles]
    return np.stack([free[rng.choice(len(free), count, replace=False)] for free in cells])


@pytest.mark.parametrize("pad", [0, 1, 5])
def test_the_fields_are_the_bfs_fields_at_any_padding(case, pad) -> None:
    obstacles, goals, _ = case
    fields = GoalFields(obstacles, goals)
    assert fields.searched == 0  # searched when read
    assert (fields.fields(pad=pad) == distance_fields(obstacles, goals, pad=pad)).all()
    assert fields.searched == 17  # 18 robots, one goal shared, each box spans what was read
    far = distance_fields(obstacles, goals, pad=pad, far=FAR)
    assert (fields.fields(far=FAR, pad=pad) == far).all()
    assert fields.dtype == np.uint16 and fields.searched == 17
    assert fields.slot[1, 4] == fields.slot[1, 2]


def test_reads_equal_indexing_the_full_fields(case) -> None:
    obstacles, goals, rng = case
    fields = GoalFields(obstacles, goals)
    full = distance_fields(obstacles, goals, pad=5)
    positions = free_cells(obstacles, 6, rng)
    rows = positions[..., 0, None] + np.array([-1, 0, 1, 0, 0])
    cols = positions[..., 1, None] + np.array([0, -1, 0, 1, 0])
    case_index, robot = np.arange(3)[:, None, None], np.arange(6)[None, :, None]
    expected = full[case_index, robot, rows + 5, cols + 5]
    assert (fields.at(rows, cols) == expected).all()
    assert (fields.at(rows, cols, far=FAR) == np.where(expected < 0, FAR, expected)).all()
    windows = cost_to_go_window(distance_fields(obstacles, goals, pad=4), positions, 4, True)
    assert (cost_to_go_window(fields, positions, 4) == windows).all()


@pytest.mark.parametrize("kind", ["open", "random", "maze"])
def test_a_box_holds_exact_distances_only(kind) -> None:
    """Reads in any order, near and far from the goals, on maps whose detours leave a box (a
    maze's corridors): every value is the full map's BFS distance."""
    rng = np.random.default_rng(3)
    if kind == "maze":
        obstacles = np.stack([maze_obstacles(41, 61, 0.3, rng) for _ in range(2)])
    else:
        density = 0.0 if kind == "open" else 0.25
        obstacles = np.stack([random_obstacles(41, 61, density, rng) for _ in range(2)])
    goals = free_cells(obstacles, 5, rng)
    full = distance_fields(obstacles, goals, pad=2)
    fields = GoalFields(obstacles, goals)
    case_index, robot = np.arange(2)[:, None, None], np.arange(5)[None, :, None]
    for _ in range(6):  # near the goals first, then anywhere: boxes grow as reads spread
        rows = goals[..., 0, None] + rng.integers(-12, 13, (2, 5, 40))
        cols = goals[..., 1, None] + rng.integers(-12, 13, (2, 5, 40))
        rows, cols = np.clip(rows, -2, 42), np.clip(cols, -2, 62)
        assert (fields.at(rows, cols) == full[case_index, robot, rows + 2, cols + 2]).all()
    assert (fields.fields(pad=2) == full).all()


def test_a_wall_between_the_goal_and_the_cell_read_is_walked_round() -> None:
    """Two cells side by side across a wall: the box around them finds no way, or a long one
    it cannot certify, and grows until the way round the wall's end is in it."""
    obstacles = np.zeros((1, 40, 40), dtype=bool)
    obstacles[0, :39, 20] = True  # the way round is at the bottom row
    fields = GoalFields(obstacles, np.array([[[5, 21]]]))
    assert fields.at(np.array([[[5]]]), np.array([[[19]]]))[0, 0, 0] == 34 + 2 + 34
    assert fields.at(np.array([[[5]]]), np.array([[[22]]]))[0, 0, 0] == 1


def test_boxes_hold_less_than_the_map_where_goals_are_near() -> None:
    """Robots a few cells from their goals on a wide floor: each field is a box around both,
    the cells held far below one map per goal, the windows exact."""
    rng = np.random.default_rng(5)
    obstacles = random_obstacles(100, 200, 0.1, rng)[None]
    goals = free_cells(obstacles, 40, rng)
    positions = np.clip(goals + rng.integers(-10, 11, goals.shape), 0, [99, 199])
    positions[0][obstacles[0][positions[0, :, 0], positions[0, :, 1]]] = goals[0][
        obstacles[0][positions[0, :, 0], positions[0, :, 1]]
    ]
    fields = GoalFields(obstacles, goals)
    expected = cost_to_go_window(distance_fields(obstacles, goals, pad=5), positions, 5, True)
    assert (cost_to_go_window(fields, positions, 5) == expected).all()
    assert fields.cells_held < 40 * 100 * 200 / 10


def test_a_pocket_off_the_goals_component_reads_unreachable_without_a_search() -> None:
    obstacles = np.zeros((1, 30, 30), dtype=bool)
    obstacles[0, 0:3, 0:3] = True
    obstacles[0, 1, 1] = False  # a free cell walled in
    fields = GoalFields(obstacles, np.array([[[20, 20]]]))
    assert fields.at(np.array([[[1]]]), np.array([[[1]]]))[0, 0, 0] == -1
    assert fields.searched == 0 and fields.cells_held == 0
    blocked = GoalFields(obstacles, np.array([[[0, 0]]]))  # a goal on an obstacle
    assert (blocked.fields() == -1).all() and blocked.searched == 0


def test_new_goals_search_only_goals_the_store_does_not_hold(case) -> None:
    obstacles, goals, _ = case
    fields = GoalFields(obstacles, goals, spare=4)
    fields.fields()
    first = fields.searched
    changed = np.zeros(goals.shape[:2], dtype=bool)
    changed[0, 0] = changed[2, 3] = True
    moved = goals.copy()
    moved[0, 0] = goals[0, 1]  # a goal another robot of the case has: shared, no search
    moved[2, 3] = np.argwhere(~obstacles[2])[0]
    fields.retarget(moved, changed)
    assert (fields.fields() == distance_fields(obstacles, moved)).all()
    assert fields.searched == first + (0 if (moved[2, 3] == goals[2]).all(-1).any() else 1)
    fields.retarget(goals, changed)  # back to the old goals: still cached, no search
    searched = fields.searched
    assert (fields.fields() == distance_fields(obstacles, goals)).all()
    assert searched == fields.searched


def test_forgotten_fields_are_reclaimed(case) -> None:
    """Goals that change over and over: the pool stays about the size of the fields held."""
    obstacles, goals, rng = case
    fields = GoalFields(obstacles, goals, spare=2)
    changed = np.ones(goals.shape[:2], dtype=bool)
    for _ in range(30):
        goals = free_cells(obstacles, 6, rng)
        fields.retarget(goals, changed)
        assert (fields.fields() == distance_fields(obstacles, goals)).all()
    assert fields.cells_held <= (18 + 2) * 12 * 15
    assert len(fields.pool) <= 3 * fields.cells_held


def test_keep_goes_on_with_the_given_cases(case) -> None:
    obstacles, goals, _ = case
    fields = GoalFields(obstacles, goals)
    fields.fields()
    fields.keep(np.array([2, 1]))
    assert (fields.fields(pad=2) == distance_fields(obstacles[[2, 1]], goals[[2, 1]], pad=2)).all()
    assert fields.cells_held <= 11 * 12 * 15 and len(fields.pool) == fields.cells_held
    changed = np.zeros((2, 6), dtype=bool)
    changed[1, 2] = True  # the shared goal of (old) case 1: its partner keeps it
    moved = goals[[2, 1]].copy()
    moved[1, 2] = moved[0, 0]
    fields.retarget(moved, changed)
    assert (fields.fields() == distance_fields(obstacles[[2, 1]], moved)).all()


def test_a_map_with_many_free_cells_gets_wider_distances() -> None:
    obstacles = np.zeros((1, 260, 260), dtype=bool)  # 67,600 free cells: beyond uint16
    fields = GoalFields(obstacles, np.array([[[0, 0]]]))
    assert fields.dtype == np.int32
    assert fields.at(np.array([[[259]]]), np.array([[[259]]]))[0, 0, 0] == 518
