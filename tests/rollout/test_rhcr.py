"""policy=rhcr (tokf.rollout.rhcr): valid joint moves in lifelong use, the plan executed as
planned, one-shot use against CBS, a new goal planned at once, the time limit with the PIBT
fallback."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tokf.expert import solve
from tokf.rollout.lifelong import lifelong_rollout
from tokf.rollout.rhcr import RhcrConfig, RhcrPolicy
from tokf.rollout.rollout import rollout
from tokf.world import GridMap, Instance, joint_move_conflicts, sample_instance
from tokf.world.grid import ACTIONS
from tokf.world.lifelong import TaskStream


def lifelong(policy, obstacles, starts, first_goals, steps, seed=0):
    """Run one case lifelong (goals from TaskStream's generator), checking every joint move;
    returns the goals reached and the moves the policy's PIBT changed."""
    tasks = TaskStream.generated(obstacles[None], first_goals[None], seed=seed)
    goals, here = tasks.reset()[0], starts.copy()
    policy.reset(obstacles, goals)
    reached = overridden = 0
    for _ in range(steps):
        after = here + ACTIONS[policy.act(here, goals)]
        assert not joint_move_conflicts(obstacles, here, after)
        overridden += int(policy.overridden.sum())
        here = after
        reached += int(tasks.update(here[None]).sum())
        goals = tasks.goals[0].copy()
    return reached, overridden


def case(seed, size=12, agents=16, density=0.1):
    rng = np.random.default_rng(seed)
    grid = GridMap.random(size, size, density, rng)
    instance = sample_instance(grid, agents, rng)
    return grid.obstacles, instance.starts, instance.goals


@pytest.mark.parametrize("seed", range(3))
def test_lifelong_moves_are_valid_and_follow_the_plan(seed):
    obstacles, starts, goals = case(seed)
    policy = RhcrPolicy(RhcrConfig(window=6, horizon=3))
    reached, overridden = lifelong(policy, obstacles, starts, goals, steps=30)
    assert reached > 0
    assert len(policy.replans) == 10 and all(replan.solved for replan in policy.replans)
    assert policy.fitted > 0  # robots given new goals were planned between replans
    assert overridden == 0  # every robot planned: PIBT never had to change a planned move


def test_one_shot_with_the_window_covering_the_plan_matches_cbs():
    """goals=None (one-shot), w = h beyond the makespan: one PBS plan, executed as planned;
    its flowtime equals CBS's optimal sum of costs on these easy cases (10 x 10, 8 robots)."""
    for seed in range(4):
        obstacles, starts, goals = case(seed, size=10, agents=8)
        optimum = solve(Instance(GridMap(obstacles), starts, goals), "cbs").sum_of_costs
        policy = RhcrPolicy(RhcrConfig(window=64, horizon=64))
        (outcome,) = rollout(policy, obstacles[None], starts[None], goals[None], 64)
        assert outcome.success
        assert outcome.flowtime == optimum
        assert len(policy.replans) == 1


def test_a_robot_given_a_new_goal_gets_a_plan_to_it():
    obstacles = np.zeros((8, 8), dtype=bool)
    starts = np.array([[0, 0], [7, 7]])
    goals = np.array([[0, 3], [7, 4]])
    policy = RhcrPolicy(RhcrConfig(window=10, horizon=10))
    policy.reset(obstacles, goals)
    here = starts
    for _ in range(3):  # robot 0 arrives at (0, 3)
        here = here + ACTIONS[policy.act(here, goals)]
    assert here[0].tolist() == [0, 3]
    goals = np.array([[5, 3], [7, 4]])  # its next goal, mid-window
    for _ in range(5):
        here = here + ACTIONS[policy.act(here, goals)]
    # Planned at once, alone (no replan before step 10): there in its BFS distance.
    assert here[0].tolist() == [5, 3]
    assert policy.fitted == 1 and len(policy.replans) == 1


def test_with_the_tasks_known_a_robot_goes_through_its_goal_on_its_plan():
    """The lifelong rollout hands RHCR the task stream: one plan covers two goals (no replan,
    nothing fitted in between), each reached in its BFS distance."""
    obstacles = np.zeros((8, 8), dtype=bool)
    starts = np.array([[[0, 0]]])
    tasks = TaskStream.from_sequences([[[[0, 3], [5, 3], [5, 0]]]])
    policy = RhcrPolicy(RhcrConfig(window=10, horizon=10))
    (outcome,) = lifelong_rollout(policy, obstacles[None], starts, tasks, max_steps=10)
    assert [t for t, *_ in outcome.goals[0].tolist()] == [0, 3, 8]  # given at 0, 3 and 8
    assert len(policy.replans) == 1 and policy.fitted == 0
    unknown = RhcrPolicy(RhcrConfig(window=10, horizon=10, known_goals=0))
    (alone,) = lifelong_rollout(unknown, obstacles[None], starts, tasks, max_steps=10)
    assert np.array_equal(alone.paths, outcome.paths) and unknown.fitted == 2


@pytest.mark.parametrize("seed", range(2))
def test_with_the_tasks_known_lifelong_moves_are_valid_and_follow_the_plan(seed):
    obstacles, starts, goals = case(seed)
    tasks = TaskStream.generated(obstacles[None], goals[None], seed=seed)
    policy = RhcrPolicy(RhcrConfig(window=6, horizon=3))
    (outcome,) = lifelong_rollout(policy, obstacles[None], starts[None], tasks, max_steps=30)
    assert outcome.goals_reached.sum() > 0  # lifelong_rollout checks every joint move
    assert all(replan.solved for replan in policy.replans)
    assert outcome.shielded_moves == 0  # every robot on its plan


def test_without_plan_new_goals_the_robot_waits_for_the_next_replan():
    obstacles = np.zeros((8, 8), dtype=bool)
    starts, goals = np.array([[0, 0]]), np.array([[0, 2]])
    policy = RhcrPolicy(RhcrConfig(window=6, horizon=4, plan_new_goals=False))
    policy.reset(obstacles, goals)
    here = starts
    for _ in range(2):
        here = here + ACTIONS[policy.act(here, goals)]
    goals = np.array([[3, 2]])
    trail = []
    for _ in range(5):
        here = here + ACTIONS[policy.act(here, goals)]
        trail.append(here[0].tolist())
    # Steps 2 and 3 still follow the first plan (wait on the old goal); the replan at step 4
    # sends it to the new one.
    assert trail[:2] == [[0, 2], [0, 2]] and trail[2:] == [[1, 2], [2, 2], [3, 2]]


def test_time_limit_falls_back_to_pibt_and_keeps_moves_valid():
    obstacles, starts, goals = case(4, size=16, agents=60, density=0.1)
    policy = RhcrPolicy(RhcrConfig(window=10, horizon=2, time_limit=0.002))
    started = time.perf_counter()
    reached, _ = lifelong(policy, obstacles, starts, goals, steps=20)
    assert time.perf_counter() - started < 20.0
    assert any(replan.timed_out for replan in policy.replans)
    assert all(replan.runtime_s < 0.5 for replan in policy.replans)
    assert reached > 0


def test_batch_and_single_case_agree():
    cases = [case(seed, size=10, agents=6) for seed in range(2)]
    obstacles = np.stack([c[0] for c in cases])
    starts, goals = np.stack([c[1] for c in cases]), np.stack([c[2] for c in cases])
    batched = RhcrPolicy()
    batched.reset(obstacles, goals)
    together = batched.act(starts, goals)
    for b in range(2):
        alone = RhcrPolicy()
        alone.reset(obstacles[b], goals[b])
        assert alone.act(starts[b], goals[b]).tolist() == together[b].tolist()


def test_config_is_checked():
    with pytest.raises(ValueError, match="horizon <= window"):
        RhcrConfig(window=4, horizon=5)
    with pytest.raises(ValueError, match="time_limit"):
        RhcrConfig(time_limit=0)
