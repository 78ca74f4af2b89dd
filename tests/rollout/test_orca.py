"""Discrete ORCA: the half-planes, the linear programs, the policy, and ``policy=orca``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from support import random_cases, run

import tokf
from tokf.rollout.orca import OrcaPolicy, orca_lines, solve_velocities
from tokf.rollout.policy import load_policy
from tokf.rollout.rollout import rollout
from tokf.world import ACTIONS, IDLE, GridMap, check_paths
from tokf.world.grid import distance_field, distance_fields


def line(normal, offset):
    """The directed line of the half-plane ``normal . v <= offset`` (``normal`` of unit length)."""
    normal = np.asarray(normal, dtype=float)
    return np.array([-normal[1], normal[0]]), offset * normal  # direction, point


def solve(constraints, pref, max_speed=1.0):
    directions = np.array([line(n, c)[0] for n, c in constraints]).reshape(1, -1, 2)
    points = np.array([line(n, c)[1] for n, c in constraints]).reshape(1, -1, 2)
    return solve_velocities(directions, points, np.array([pref], float), max_speed)[0]


# RVO2's linearProgram1/2/3 (Agent.cpp), transcribed literally, as the reference on random LPs.
def _det(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _rvo2_lp1(lines, k, radius, opt, direction_opt, result):
    (point, direction), eps = lines[k], 1e-5
    dot = point @ direction
    disc = dot * dot + radius * radius - point @ point
    if disc < 0:
        return False, result
    t_left, t_right = -dot - math.sqrt(disc), -dot + math.sqrt(disc)
    for p_i, d_i in lines[:k]:
        den, num = _det(direction, d_i), _det(d_i, point - p_i)
        if abs(den) <= eps:
            if num < 0:
                return False, result
            continue
        if den >= 0:
            t_right = min(t_right, num / den)
        else:
            t_left = max(t_left, num / den)
        if t_left > t_right:
            return False, result
    if direction_opt:
        return True, point + (t_right if opt @ direction > 0 else t_left) * direction
    t = min(max(direction @ (opt - point), t_left), t_right)
    return True, point + t * direction


def _rvo2_lp2(lines, radius, opt, direction_opt):
    if direction_opt:
        result = radius * opt
    elif opt @ opt > radius * radius:
        result = radius * opt / np.linalg.norm(opt)
    else:
        result = opt
    for k, (point, direction) in enumerate(lines):
        if _det(direction, point - result) > 0:
            ok, new = _rvo2_lp1(lines, k, radius, opt, direction_opt, result)
            if not ok:
                return k, result
            result = new
    return len(lines), result


def _rvo2_lp3(lines, begin, radius, result):
    distance = 0.0
    for i in range(begin, len(lines)):
        p_i, d_i = lines[i]
        if _det(d_i, p_i - result) > distance:
            projected = []
            for p_j, d_j in lines[:i]:
                den = _det(d_i, d_j)
                if abs(den) <= 1e-5:
                    if d_i @ d_j > 0:
                        continue
                    point = 0.5 * (p_i + p_j)
                else:
                    point = p_i + (_det(d_j, p_i - p_j) / den) * d_i
                projected.append((point, (d_j - d_i) / np.linalg.norm(d_j - d_i)))
            fail, new = _rvo2_lp2(projected, radius, np.array([-d_i[1], d_i[0]]), True)
            if fail == len(projected):
                result = new
            distance = _det(d_i, p_i - result)
    return result


def _max_violation(directions, points, v):
    return max([0.0] + [_det(d, p - v) for d, p in zip(directions, points)])


def test_lp_without_constraints_clips_to_the_speed_disc():
    np.testing.assert_allclose(solve([], [0.3, -0.4]), [0.3, -0.4])
    np.testing.assert_allclose(solve([], [3.0, 4.0]), [0.6, 0.8])


def test_lp_single_constraint_projects_on_its_line():
    assert np.allclose(solve([([1, 0], 0.2)], [1.0, 0.0]), [0.2, 0.0])
    assert np.allclose(solve([([1, 0], 0.2)], [0.5, 0.5]), [0.2, 0.5])
    assert np.allclose(solve([([1, 0], 0.2)], [-0.5, 0.5]), [-0.5, 0.5])  # already allowed
    # The projection on the line leaves the disc: the line meets the circle instead.
    assert np.allclose(solve([([1, 0], 0.6)], [2.0, 2.0]), [0.6, 0.8])


def test_lp_two_constraints_meet_at_a_corner():
    assert np.allclose(solve([([1, 0], 0.2), ([0, 1], 0.3)], [1.0, 1.0]), [0.2, 0.3])
    # The corner is off the disc: the optimum is where one line meets the circle.
    assert np.allclose(solve([([1, 0], 0.6), ([0, 1], 0.9)], [1.0, 1.0]), [0.6, 0.8])


def test_lp_infeasible_minimises_the_largest_violation():
    # x >= 0.9 and y >= 0.9 cannot hold inside the unit disc: the least violation is on the
    # diagonal, on the circle, whatever the preferred velocity.
    half = 1 / math.sqrt(2)
    for pref in ([0.0, 0.0], [-1.0, 0.3]):
        result = solve([([-1, 0], -0.9), ([0, -1], -0.9)], pref)
        np.testing.assert_allclose(result, [half, half], atol=1e-4)
    # x >= 0.5 and x <= -0.5: every velocity with x = 0 violates both by 0.5; of those, the
    # one nearest the preferred velocity.
    result = solve([([-1, 0], -0.5), ([1, 0], -0.5)], [0.3, 0.4])
    np.testing.assert_allclose(result, [0.0, 0.4], atol=1e-6)


def test_lp_matches_rvo2_on_random_problems():
    rng = np.random.default_rng(0)
    for _ in range(300):
        m = int(rng.integers(0, 7))
        angle = rng.uniform(0, 2 * np.pi, m)
        directions = np.stack([np.cos(angle), np.sin(angle)], -1)
        points = rng.uniform(-1.5, 1.5, (m, 2))
        pref = rng.uniform(-1.2, 1.2, 2)
        ours = solve_velocities(directions[None], points[None], pref[None])[0]
        lines = list(zip(points, directions))
        fail, reference = _rvo2_lp2(lines, 1.0, pref, False)
        if fail == m:  # feasible: the optimum is unique, both find it
            np.testing.assert_allclose(ours, reference, atol=1e-9)
        else:  # ours is the exact min-max; RVO2's incremental answer is never better
            reference = _rvo2_lp3(lines, fail, 1.0, reference)
            assert np.linalg.norm(ours) <= 1 + 1e-6
            worst = _max_violation(directions, points, ours)
            assert worst <= _max_violation(directions, points, reference) + 1e-7


def test_solver_handles_padding_lines():
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(20, 4, 2))
    directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
    points = rng.uniform(-1, 1, (20, 4, 2))
    pref = rng.uniform(-1, 1, (20, 2))
    valid = np.ones((20, 4), bool)
    valid[:, 2:] = False
    padded = solve_velocities(directions, points, pref, valid=valid)
    np.testing.assert_allclose(padded, solve_velocities(directions[:, :2], points[:, :2], pref))


def allowed(direction, point, v):
    return _det(direction, np.asarray(v, float) - point) >= -1e-12


def test_orca_lines_cut_off_circle_leg_and_collision():
    # A standing neighbour one cell ahead: speed towards it capped at (1 - 0.8) / 2 / 2.
    d, p = orca_lines(np.array([[[0.0, 1.0]]]), np.zeros((1, 1, 2)), np.zeros((1, 2)), 0.8, 2.0)
    assert allowed(d[0, 0], p[0, 0], [0.0, 0.05]) and not allowed(d[0, 0], p[0, 0], [0, 0.06])
    assert allowed(d[0, 0], p[0, 0], [0.7, 0.05])
    # Closing in at speed 1 from two cells: a leg of the cone, tangent to the neighbour's disc.
    rel_position, rel_velocity = np.array([[[0.0, 2.0]]]), np.array([[[0.0, 1.0]]])
    d, p = orca_lines(rel_position, rel_velocity, np.array([[0.0, 0.5]]), 0.8, 2.0)
    assert abs(abs(_det(d[0, 0], rel_position[0, 0])) - 0.8) < 1e-12
    u = 2 * (p[0, 0] - [0.0, 0.5])  # the smallest change taking the relative velocity out
    assert abs(_det(d[0, 0], rel_velocity[0, 0] + u)) < 1e-12
    assert abs(u @ d[0, 0]) < 1e-12
    # Overlapping discs: must separate within one step, half each.
    d, p = orca_lines(np.array([[[0.0, 0.5]]]), np.zeros((1, 1, 2)), np.zeros((1, 2)), 0.8, 2.0)
    assert allowed(d[0, 0], p[0, 0], [0.0, -0.15]) and not allowed(d[0, 0], p[0, 0], [0, -0.1])


def test_distance_fields_equal_bfs():
    rng = np.random.default_rng(2)
    maps = np.stack([GridMap.random(9, 11, 0.25, rng).obstacles for _ in range(3)])
    goals = np.stack([np.argwhere(~m)[rng.choice((~m).sum(), 4, replace=False)] for m in maps])
    fields = distance_fields(maps, goals)
    for b in range(3):
        for n in range(4):
            np.testing.assert_array_equal(fields[b, n], distance_field(maps[b], goals[b, n]))


OPEN = np.zeros((7, 7), bool)


def test_two_agents_swap_in_an_open_map():
    starts, goals = np.array([[[3, 0], [3, 6]]]), np.array([[[3, 6], [3, 0]]])
    outcome = rollout(OrcaPolicy(), OPEN[None], starts, goals, max_steps=18)[0]
    assert outcome.success
    assert check_paths(OPEN, starts[0], goals[0], outcome.paths) == []
    assert outcome.flowtime <= 2 * 6 + 6


def test_single_agent_follows_its_shortest_path():
    grid = GridMap.from_rows(["....@...", ".@@.@.@.", ".@....@.", ".@@@@.@.", "........"])
    start, goal = np.array([0, 0]), np.array([2, 2])  # around a wall
    outcome = rollout(OrcaPolicy(), grid.obstacles[None], start[None, None], goal[None, None], 40)
    distance = distance_field(grid.obstacles, tuple(goal))
    assert outcome[0].success
    assert outcome[0].flowtime == distance[tuple(start)] == 6  # Manhattan: 4
    path = outcome[0].paths[0]
    assert [distance[tuple(c)] for c in path] == list(range(6, -1, -1))


def test_rollouts_are_deterministic_for_a_seed_and_obey_the_rules():
    obstacles, starts, goals = random_cases()
    first = rollout(OrcaPolicy(seed=3), obstacles, starts, goals, 40, seed=1)
    again = rollout(OrcaPolicy(seed=3), obstacles, starts, goals, 40, seed=1)
    for a, b, case in zip(first, again, range(len(first))):
        assert all(np.array_equal(p, q) for p, q in zip(a.paths, b.paths))
        assert check_paths(obstacles[case], starts[case], None, a.paths) == []
    assert sum(o.success for o in first) >= 1
    # Another seed perturbs the preferred velocities differently.
    velocities = []
    for seed in (0, 1):
        policy = OrcaPolicy(seed=seed)
        policy.reset(obstacles, goals)
        velocities.append(policy.velocities(starts))
    assert not np.allclose(*velocities)


def test_batch_gives_the_single_case_actions():
    obstacles, starts, goals = random_cases(batch=4, num_agents=10, seed=5)
    outcomes = rollout(OrcaPolicy(), obstacles, starts, goals, 12)
    steps = min(o.steps for o in outcomes) + 1
    # B x T x N x 2: positions the agents really went through
    trajectory = np.stack([np.stack(o.paths, 1)[:steps] for o in outcomes])
    assert steps > 3
    batched = OrcaPolicy()
    batched.reset(obstacles, goals)
    singles = [OrcaPolicy() for _ in range(len(obstacles))]
    for case, policy in enumerate(singles):
        policy.reset(obstacles[case], goals[case])  # the single-case API: no batch axis
    for t in range(trajectory.shape[1]):
        actions = batched.act(trajectory[:, t])
        for case, policy in enumerate(singles):
            np.testing.assert_array_equal(policy.act(trajectory[case, t]), actions[case])


def test_discretization_never_moves_into_an_obstacle_or_off_the_map():
    rng = np.random.default_rng(4)
    obstacles = GridMap.random(6, 6, 0.4, rng).obstacles
    free = np.argwhere(~obstacles)
    policy = OrcaPolicy()
    policy.reset(obstacles, free[:1])
    positions = free[None]
    for _ in range(20):
        velocity = rng.uniform(-1, 1, (1, len(free), 2)) * 1.5
        actions = policy.discretize(positions, velocity)
        target = positions + ACTIONS[actions]
        assert ((target >= 0) & (target < 6)).all()
        assert not obstacles[target[..., 0], target[..., 1]].any()
    # An allowed move is the nearest action; a blocked one falls back to the next nearest.
    obstacles = np.zeros((3, 3), bool)
    obstacles[1, 2] = True
    policy.reset(obstacles, np.array([[0, 0]]))
    here = np.array([[[1, 1]]])
    assert policy.discretize(here, np.array([[[0.0, 0.9]]]))[0, 0] == IDLE  # right is blocked
    assert policy.discretize(here, np.array([[[0.7, 0.9]]]))[0, 0] == 2  # so: down
    assert policy.discretize(here, np.array([[[0.0, -0.9]]]))[0, 0] == 1  # left is free
    assert policy.discretize(np.array([[[0, 0]]]), np.array([[[-0.9, 0.0]]]))[0, 0] == IDLE


def test_load_policy_orca():
    for policy in (load_policy("orca"), tokf.load_policy("orca")):
        assert isinstance(policy, OrcaPolicy)
        policy.reset(OPEN, np.array([[0, 3], [6, 3]]))
        actions = policy.act(np.array([[0, 0], [6, 6]]))
        assert actions.shape == (2,)
        assert list(actions) == [3, 1]  # right, left: straight towards their goals


def test_velocity_mode_is_checked():
    with pytest.raises(ValueError, match="velocity"):
        OrcaPolicy(velocity="sideways")


def test_planned_velocity_mode_runs():
    obstacles, starts, goals = random_cases(batch=2)
    outcomes = rollout(OrcaPolicy(velocity="planned"), obstacles, starts, goals, 30)
    for case, outcome in enumerate(outcomes):
        assert check_paths(obstacles[case], starts[case], None, outcome.paths) == []


def test_tokf_evaluate_policy_orca(smoke_dataset, tmp_path):
    out = tmp_path / "eval"
    result = run(
        "tokf-evaluate",
        "policy=orca",
        f"instances={smoke_dataset / 'test'}",
        f"out_dir={out}",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases"] == 3 and summary["policy"] == "orca"
    assert len((out / "results.csv").read_text().splitlines()) == 4
