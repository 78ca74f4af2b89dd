"""CBS / ECBS against hand-made instances, an exhaustive joint search and an independent checker."""

from __future__ import annotations

import heapq
import itertools
import time

import numpy as np
import pytest

from tokf.expert import Solution, SolverError, SolverTimeout, solve
from tokf.world.grid import GridMap
from tokf.world.instance import Instance, sample_instance

MOVES = ((-1, 0), (0, -1), (1, 0), (0, 1), (0, 0))


# -- independent references ------------------------------------------------------------------------


def check_plan(instance: Instance, paths: list[np.ndarray]) -> None:
    """Assert the plan obeys SPEC §1 with agents staying at their goals after their paths end."""
    grid = instance.grid
    assert len(paths) == instance.num_agents
    for i, path in enumerate(paths):
        path = np.asarray(path)
        assert path.ndim == 2 and path.shape[1] == 2
        assert tuple(path[0]) == tuple(instance.starts[i]), f"agent {i} does not start right"
        assert tuple(path[-1]) == tuple(instance.goals[i]), f"agent {i} does not end on its goal"
        if len(path) > 1:
            assert tuple(path[-2]) != tuple(path[-1]), f"agent {i} has an untrimmed final wait"
        for (r0, c0), (r1, c1) in zip(path[:-1].tolist(), path[1:].tolist()):
            assert abs(r0 - r1) + abs(c0 - c1) <= 1, f"agent {i} jumps"
        for r, c in path.tolist():
            assert 0 <= r < grid.height and 0 <= c < grid.width and not grid.obstacles[r, c]
    horizon = max(len(p) for p in paths)

    def at(i: int, t: int) -> tuple[int, int]:
        p = paths[i]
        return tuple(p[min(t, len(p) - 1)].tolist())

    for t in range(horizon + 1):
        cells = [at(i, t) for i in range(len(paths))]
        assert len(set(cells)) == len(cells), f"vertex conflict at t={t}: {cells}"
        if t > 0:
            for i, j in itertools.combinations(range(len(paths)), 2):
                swap = (
                    at(i, t) == at(j, t - 1) and at(j, t) == at(i, t - 1) and at(i, t) != at(j, t)
                )
                assert not swap, f"agents {i} and {j} swap at t={t}"


def joint_optimum(instance: Instance) -> int:
    """Optimal sum of costs by A* over joint states (positions, which agents have settled).

    A settled agent stays on its goal for good; each step costs one per unsettled agent, so an
    agent's cost is the time it settles, i.e. its last arrival at its goal.
    """
    grid = instance.grid
    k = instance.num_agents
    starts = tuple(map(tuple, instance.starts.tolist()))
    goals = tuple(map(tuple, instance.goals.tolist()))
    dist = [grid.distance_from(g) for g in goals]

    def h(pos, done):
        return sum(0 if done[i] else int(dist[i][pos[i]]) for i in range(k))

    def settle_options(pos, done):
        # Each unsettled agent on its goal may settle or not.
        free = [i for i in range(k) if not done[i] and pos[i] == goals[i]]
        for choice in itertools.product((False, True), repeat=len(free)):
            new = list(done)
            for i, c in zip(free, choice):
                new[i] = c
            yield tuple(new)

    heap = []
    best = {}
    for done in settle_options(starts, (False,) * k):
        state = (starts, done)
        best[state] = 0
        heapq.heappush(heap, (h(starts, done), 0, state))
    while heap:
        f, g, (pos, done) = heapq.heappop(heap)
        if best.get((pos, done)) != g:
            continue
        if all(done):
            return g
        step_cost = sum(not d for d in done)
        options = []
        for i in range(k):
            if done[i]:
                options.append([pos[i]])
                continue
            opts = []
            for dr, dc in MOVES:
                r, c = pos[i][0] + dr, pos[i][1] + dc
                if grid.is_free((r, c)):
                    opts.append((r, c))
            options.append(opts)
        for nxt in itertools.product(*options):
            if len(set(nxt)) < k:
                continue
            if any(
                nxt[i] == pos[j] and nxt[j] == pos[i] and i != j
                for i in range(k)
                for j in range(i + 1, k)
            ):
                continue
            for ndone in settle_options(nxt, done):
                state = (nxt, ndone)
                ng = g + step_cost
                if best.get(state, 1 << 30) > ng:
                    best[state] = ng
                    heapq.heappush(heap, (ng + h(nxt, ndone), ng, state))
    raise AssertionError("no joint solution")


def make(rows: str, starts, goals) -> Instance:
    return Instance(GridMap.from_rows(rows), np.array(starts), np.array(goals))


def random_instances(count: int, seed: int):
    rng = np.random.default_rng(seed)
    made = 0
    while made < count:
        size = int(rng.choice([4, 5]))
        grid = GridMap.random(size, size, 0.15, rng)
        n = int(rng.integers(2, 5 if size == 4 else 4))
        if grid.largest_component().sum() < n + 3:
            continue
        yield sample_instance(grid, n, rng)
        made += 1


# -- hand-made instances ---------------------------------------------------------------------------


def test_agent_already_at_goal_costs_zero():
    inst = make("...\n...", [(0, 0), (1, 2)], [(0, 0), (1, 2)])
    for solver in ("cbs", "ecbs"):
        sol = solve(inst, solver=solver)
        assert sol.sum_of_costs == 0 and sol.makespan == 0
        assert [p.tolist() for p in sol.paths] == [[[0, 0]], [[1, 2]]]


def test_single_agent_shortest_path():
    inst = make("....\n.@@.\n....", [(0, 0)], [(2, 3)])
    sol = solve(inst)
    assert sol.sum_of_costs == 5 and sol.optimal and sol.suboptimality_bound == 1.0
    check_plan(inst, sol.paths)


def test_corridor_swap_through_side_pocket():
    # Two agents swap ends of a corridor; one must duck into the pocket under the middle.
    rows = ".....\n@@.@@"
    inst = make(rows, [(0, 0), (0, 4)], [(0, 4), (0, 0)])
    sol = solve(inst)
    check_plan(inst, sol.paths)
    # One agent waits in the pocket for a step: 4 + 4 + 2 (in and out) + 1 (the wait).
    assert sol.sum_of_costs == joint_optimum(inst) == 11


def test_bottleneck_forces_a_wait():
    # Both agents need the single door cell (1, 1); one goes through first, the other waits.
    rows = "...\n@.@\n..."
    inst = make(rows, [(0, 0), (0, 2)], [(2, 1), (2, 0)])
    sol = solve(inst)
    check_plan(inst, sol.paths)
    assert sol.sum_of_costs == joint_optimum(inst)
    lone = [
        int(inst.grid.distance_from(tuple(g))[tuple(s)]) for s, g in zip(inst.starts, inst.goals)
    ]
    assert sol.sum_of_costs == sum(lone) + 1


def test_agent_leaves_its_goal_and_comes_back():
    # Agent 0 starts on its goal in a dead-end corridor; agent 1 must pass through it to reach the
    # far end, so agent 0 steps aside into the pocket and returns.
    rows = "....\n@.@@"
    inst = make(rows, [(0, 1), (0, 0)], [(0, 1), (0, 3)])
    sol = solve(inst)
    check_plan(inst, sol.paths)
    assert sol.sum_of_costs == joint_optimum(inst)
    assert len(sol.paths[0]) > 1  # it moved away and back
    # Agent 0 settles on the corridor cell above a pocket that agent 1 has to pass; it steps
    # into the pocket and back (a target conflict: it can settle only after agent 1 passed).
    inst = make(".....\n@@.@@", [(0, 1), (0, 0)], [(0, 2), (0, 4)])
    sol = solve(inst)
    check_plan(inst, sol.paths)
    assert sol.sum_of_costs == joint_optimum(inst) == 7
    assert sol.paths[0].tolist()[-2:] == [[1, 2], [0, 2]]


def test_json_dict_is_plain():
    inst = make("...\n...", [(0, 0), (1, 2)], [(1, 2), (0, 0)])
    d = solve(inst).to_json_dict()
    assert set(d) >= {
        "paths",
        "sum_of_costs",
        "makespan",
        "solver",
        "optimal",
        "runtime_s",
        "suboptimality_bound",
    }
    assert isinstance(d["paths"][0][0][0], int) and isinstance(d["sum_of_costs"], int)
    assert d["solver"] == "cbs" and d["optimal"] is True


def test_unknown_solver():
    inst = make("..", [(0, 0)], [(0, 1)])
    with pytest.raises(SolverError):
        solve(inst, solver="magic")


# -- random instances against the joint search ---------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_cbs_is_optimal_on_random_small_maps(seed):
    for inst in random_instances(10, seed):
        sol = solve(inst, solver="cbs", time_limit=20)
        assert isinstance(sol, Solution)
        check_plan(inst, sol.paths)
        assert sol.sum_of_costs == joint_optimum(inst), (
            inst.grid.to_rows(),
            inst.starts,
            inst.goals,
        )
        assert sol.lower_bound == sol.sum_of_costs
        assert sol.sum_of_costs == sum(len(p) - 1 for p in sol.paths)
        assert sol.makespan == max(len(p) - 1 for p in sol.paths)


def _medium_instances(count: int, seed: int, agents: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        grid = GridMap.random(10, 10, 0.1, rng)
        yield sample_instance(grid, agents, rng)


@pytest.mark.parametrize("weight", [1.1, 1.5])
def test_ecbs_within_bound_of_cbs(weight):
    for inst in itertools.chain(random_instances(10, 7), _medium_instances(6, 8, 8)):
        opt = solve(inst, solver="cbs", time_limit=20)
        sub = solve(inst, solver="ecbs", weight=weight, time_limit=20)
        check_plan(inst, sub.paths)
        assert opt.sum_of_costs <= sub.sum_of_costs <= weight * opt.sum_of_costs + 1e-9
        assert sub.lower_bound <= opt.sum_of_costs
        assert not sub.optimal and sub.suboptimality_bound == weight


def test_cbs_on_medium_instances_is_valid():
    for inst in _medium_instances(8, 3, 10):
        sol = solve(inst, time_limit=20)
        check_plan(inst, sol.paths)
        assert sol.sum_of_costs >= int(inst.lower_bounds().sum())


# -- limits and determinism ----------------------------------------------------------------


def _hard_instance() -> Instance:
    rng = np.random.default_rng(5)
    grid = GridMap.random(20, 20, 0.1, rng)
    return sample_instance(grid, 60, rng)


def test_node_limit_raises_timeout():
    inst = _hard_instance()
    for solver in ("cbs", "ecbs"):
        started = time.perf_counter()
        with pytest.raises(SolverTimeout, match="node"):
            solve(inst, solver=solver, node_limit=3)
        assert time.perf_counter() - started < 10


def test_time_limit_raises_timeout_quickly():
    inst = _hard_instance()
    started = time.perf_counter()
    with pytest.raises(SolverTimeout, match=r"cbs: unsolved within 0.2 s"):
        solve(inst, solver="cbs", time_limit=0.2)
    assert time.perf_counter() - started < 3


def test_deterministic():
    for inst in _medium_instances(3, 11, 12):
        for solver in ("cbs", "ecbs"):
            a = solve(inst, solver=solver)
            b = solve(inst, solver=solver)
            assert [p.tolist() for p in a.paths] == [p.tolist() for p in b.paths]
            assert a.high_level_nodes == b.high_level_nodes


def test_every_improvement_keeps_cbs_optimal():
    """Switching off each CBSH2 improvement must not change the optimal sum of costs."""
    from tokf.expert.astar import SearchSpace
    from tokf.expert.cbs import CBS, Deadline, Shared

    variants = [
        {},
        {"heuristic": False},
        {"bypass": False},
        {"target_reasoning": False},
        {"rectangle_reasoning": False},
    ]
    checked = 0
    for inst in itertools.chain(random_instances(10, 1), _medium_instances(8, 22, 12)):
        costs = set()
        for options in variants:
            space = SearchSpace(inst)
            shared = Shared(space, time.perf_counter() + 2)
            agents = list(range(space.num_agents))
            try:
                result = CBS(shared, agents, [None] * len(agents), None, 100, **options).run()
            except Deadline:
                continue
            if result.solved:  # (some tiny random maps are unsolvable: no verdict there)
                costs.add(result.cost)
        assert len(costs) <= 1, costs
        checked += len(costs)
    assert checked >= 10
