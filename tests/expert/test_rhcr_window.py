"""RHCR's windowed PBS (tokf.expert.rhcr): conflict-free windows checked by the world's own
joint-move checker, CBS's optimum where the window covers the whole plan, the shortest path
beyond the window, reservations, and the time limit."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tokf.expert import SolverError, SolverTimeout, solve
from tokf.expert.rhcr import WindowedSolver, cell_at, window_conflicts
from tokf.world import GridMap, Instance, check_paths, joint_move_conflicts, sample_instance
from tokf.world.grid import parse_rows


def positions(solver: WindowedSolver, paths, t: int) -> np.ndarray:
    """``N x 2`` ``(row, col)`` of the paths at time ``t`` (a robot stays on its last cell)."""
    return np.array([divmod(cell_at(path, t), solver.width) for path in paths])


def assert_window_valid(solver: WindowedSolver, paths, window: int) -> None:
    """Every step of the window a valid joint move (SPEC §1), by the world's checker; every
    path a chain of moves along free cells."""
    for t in range(window):
        before, after = positions(solver, paths, t), positions(solver, paths, t + 1)
        assert not joint_move_conflicts(solver.obstacles, before, after), (t, before, after)
    for path in paths:
        for u, v in zip(path, path[1:]):
            assert v in solver.neighbours[u]


def random_case(seed: int, size: int = 10, agents: int = 8, density: float = 0.1):
    rng = np.random.default_rng(seed)
    grid = GridMap.random(size, size, density, rng)
    return grid, sample_instance(grid, agents, rng)


@pytest.mark.parametrize("seed", range(6))
def test_window_is_conflict_free(seed):
    grid, instance = random_case(seed, size=12, agents=20)
    solver = WindowedSolver(grid.obstacles)
    starts, goals = solver.cells(instance.starts), solver.cells(instance.goals)
    plan = solver.solve(starts, goals, window=5, time_limit=10.0)
    assert plan.solved and all(plan.planned)
    assert_window_valid(solver, plan.paths, 5)
    assert not window_conflicts(plan.paths, 5)
    for path, start, goal in zip(plan.paths, starts, goals):
        assert path[0] == start and path[-1] == goal


def test_beyond_the_window_each_robot_takes_a_shortest_path():
    grid, instance = random_case(1, size=12, agents=20)
    solver = WindowedSolver(grid.obstacles)
    window = 3
    goals = solver.cells(instance.goals)
    plan = solver.solve(solver.cells(instance.starts), goals, window, time_limit=10.0)
    assert plan.solved
    longer = [(path, goal) for path, goal in zip(plan.paths, goals) if len(path) - 1 > window]
    assert longer
    for path, goal in longer:
        assert len(path) - 1 - window == solver.distances(goal)[path[window]]


def test_shared_goals_are_planned_too():
    """Lifelong goals are drawn independently: two robots may have one goal. The second to
    arrive cannot settle on it within the window, and the window stays valid."""
    grid, instance = random_case(2, size=10, agents=6)
    solver = WindowedSolver(grid.obstacles)
    goals = solver.cells(instance.goals)
    goals[1] = goals[0]
    plan = solver.solve(solver.cells(instance.starts), goals, window=8, time_limit=10.0)
    assert plan.solved
    assert_window_valid(solver, plan.paths, 8)
    assert len(plan.paths[0]) - 1 > 8 or len(plan.paths[1]) - 1 > 8


def test_with_the_window_covering_the_plan_pbs_matches_cbs_on_easy_cases():
    """One-shot instances, window longer than any path: windowed PBS is plain PBS. On these
    easy cases (10 x 10, 8 robots) it finds CBS's optimal sum of costs in all but at most
    two of twenty, and is never more than 5% above it."""
    equal = 0
    for seed in range(20):
        grid, instance = random_case(seed)
        optimum = solve(instance, "cbs", time_limit=30.0).sum_of_costs
        solver = WindowedSolver(grid.obstacles)
        plan = solver.solve(
            solver.cells(instance.starts), solver.cells(instance.goals), 64, time_limit=10.0
        )
        assert plan.solved
        assert_window_valid(solver, plan.paths, 64)
        assert optimum <= plan.sum_of_costs <= 1.05 * optimum
        equal += plan.sum_of_costs == optimum
    assert equal >= 18


def test_corridor_needs_an_order():
    """Two robots meet head-on in a corridor with one pocket: alone each takes the straight
    way, so one of them must be put first and the other step into the pocket."""
    obstacles = parse_rows(["#####.####", "..........", "##########"])
    solver = WindowedSolver(obstacles)
    starts, goals = [1 * 10 + 0, 1 * 10 + 9], [1 * 10 + 9, 1 * 10 + 0]
    plan = solver.solve(starts, goals, window=20, time_limit=10.0)
    assert plan.solved and plan.high_level_nodes > 1
    assert_window_valid(solver, plan.paths, 20)
    assert 5 in set(plan.paths[0]) | set(plan.paths[1])  # someone used the pocket


@pytest.mark.parametrize("seed", range(3))
def test_with_known_goals_paths_go_on_to_the_next_goals_conflict_free(seed):
    grid, instance = random_case(seed, size=12, agents=20)
    solver = WindowedSolver(grid.obstacles)
    starts, goals = solver.cells(instance.starts), solver.cells(instance.goals)
    rng = np.random.default_rng(seed)
    free = np.flatnonzero(~grid.obstacles.ravel())
    upcoming = [rng.choice(free, 3, replace=False).tolist() for _ in starts]
    window = 8
    plan = solver.solve(starts, goals, window, 10.0, upcoming)
    assert plan.solved
    assert_window_valid(solver, plan.paths, window)
    assert not window_conflicts(plan.paths, window)
    went_on = 0
    for path, goal, later in zip(plan.paths, goals, upcoming):
        # Its goals in order, each leg ending where the next begins; the path ends at the last.
        at, reached = 0, []
        for cell in [goal, *later]:
            if cell not in path[at:]:
                break
            at = path.index(cell, at)
            reached.append(at)
        assert reached and reached[-1] == len(path) - 1
        if reached[0] < window:
            went_on += len(reached) > 1  # arrived inside the window: it goes on
    assert went_on > 0


def test_a_robot_with_a_known_next_goal_does_not_settle_on_its_goal():
    """A one-row corridor: robot 0 (cell 0, goal 3) follows robot 1 (cell 2, goal 4). Told
    nothing more it settles on 3 for the window; told its next goal (1), it turns back."""
    grid = GridMap(parse_rows(["....."]))
    solver = WindowedSolver(grid.obstacles)
    stop = solver.solve([0, 2], [3, 4], window=6, time_limit=10.0)
    on = solver.solve([0, 2], [3, 4], window=6, time_limit=10.0, upcoming=[[1], [0]])
    assert stop.solved and on.solved
    assert stop.paths[0][-1] == 3  # without its next goal it settles on 3
    assert 1 in on.paths[0][on.paths[0].index(3) :]  # with it, it turns back towards 1
    assert_window_valid(solver, on.paths, 6)


def test_plan_one_keeps_off_the_reservations():
    obstacles = np.zeros((5, 5), dtype=bool)
    solver = WindowedSolver(obstacles)
    # A robot crossing the middle row left to right holds each of its cells at its time.
    reserved = [tuple(2 * 5 + col for col in range(5))]
    path = solver.plan_one(0 * 5 + 2, 4 * 5 + 2, reserved, window=6)
    assert path is not None and path[0] == 2 and path[-1] == 22
    assert_window_valid(solver, [reserved[0], path], 6)
    assert len(path) - 1 >= 4


def test_time_limit_is_honoured_and_keeps_a_conflict_free_part():
    grid, instance = random_case(3, size=20, agents=120, density=0.1)
    solver = WindowedSolver(grid.obstacles)
    started = time.perf_counter()
    plan = solver.solve(
        solver.cells(instance.starts), solver.cells(instance.goals), 10, time_limit=0.05
    )
    assert time.perf_counter() - started < 1.0
    assert plan.timed_out and not plan.solved
    kept = [path for path in plan.paths if path is not None]
    assert not window_conflicts(kept, 10)


@pytest.mark.parametrize("seed", range(4))
def test_rolling_horizon_plan_is_valid_and_ends_on_the_goals(seed):
    grid, instance = random_case(seed, size=10, agents=16)
    solution = solve(instance, "rhcr", window=4, horizon=2, time_limit=30.0)
    assert solution.solver == "rhcr" and not solution.optimal
    assert solution.lower_bound == instance.lower_bounds().sum() <= solution.sum_of_costs
    assert solution.sum_of_costs == sum(len(path) - 1 for path in solution.paths)
    assert check_paths(grid.obstacles, instance.starts, instance.goals, solution.paths) == []
    # Trailing waits trimmed: each path's last step is onto its goal (or it never moved).
    for path, goal in zip(solution.paths, instance.goals):
        assert (path[-1] == goal).all() and (len(path) == 1 or (path[-2] != goal).any())


def test_rolling_horizon_agrees_with_cbs_where_the_window_covers_the_plan():
    grid, instance = random_case(2, size=8, agents=4)
    assert (
        solve(instance, "rhcr", window=40, horizon=40).sum_of_costs
        == solve(instance, "cbs").sum_of_costs
    )


def test_rolling_horizon_gives_up_on_a_livelock_or_a_bad_horizon():
    # Two robots swapping ends of a dead-end corridor: no plan exists, RHCR waits forever.
    grid = GridMap(parse_rows(["...."]))
    instance = Instance(grid, [(0, 0), (0, 3)], [(0, 3), (0, 0)])
    with pytest.raises(SolverTimeout, match="off their goals after|no conflict-free window"):
        solve(instance, "rhcr", window=3, horizon=1, time_limit=5.0)
    with pytest.raises(SolverError, match="1 <= horizon <= window"):
        solve(random_case(0)[1], "rhcr", window=2, horizon=3)
