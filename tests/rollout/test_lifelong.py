"""Lifelong rollout: known arrivals in a corridor, valid moves under every execution, new goals
planned for (fields, guides), batches equal to cases alone, and the evaluation's files."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch
from support import random_cases

import tokf
from tokf.rollout.execution import preset_names
from tokf.rollout.lifelong import evaluate_lifelong, lifelong_rollout
from tokf.rollout.rollout import rollout
from tokf.world import GridMap, Instance, check_paths, write_scen
from tokf.world.fields import GoalFields
from tokf.world.grid import distance_fields
from tokf.world.lifelong import TaskStream
from tokf.world.pibt import swap_guides

LEARNED = "tokf_sage_k3_ctg_mixed"


@pytest.fixture(autouse=True, scope="module")
def one_torch_thread():
    """Batches of a few robots: one thread is faster, and steady on a busy machine (several
    threads spin-wait for each other there)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize("name", ["pibt", "no_learning", "orca"])
def test_one_robot_in_a_corridor_reaches_its_goals_at_known_steps(name) -> None:
    obstacles = GridMap.from_rows(".......").obstacles
    tasks = TaskStream.from_sequences([[[[0, 3], [0, 1], [0, 6]]]])
    [outcome] = lifelong_rollout(tokf.load_policy(name), obstacles, [[[0, 0]]], tasks, 16)
    # 3 steps to (0, 3), 2 back to (0, 1), 5 on to (0, 6), then the sequence again.
    given = [[0, 0, 3], [3, 0, 1], [5, 0, 6], [10, 0, 3], [13, 0, 1], [15, 0, 6]]
    assert outcome.goals[0].tolist() == given
    assert outcome.goals_reached.tolist() == [5]
    assert outcome.throughput == 5 / 16
    assert outcome.paths.shape == (17, 1, 2)
    assert outcome.paths[:4, 0, 1].tolist() == [0, 1, 2, 3]


def test_pibt_priority_drops_on_each_arrival() -> None:
    # PIBT's clock: steps since the robot last stood on its goal, lifelong as one-shot.
    obstacles = GridMap.from_rows(".......").obstacles
    tasks = TaskStream.from_sequences([[[[0, 3], [0, 1]]]])
    policy = tokf.load_policy("pibt", "pibt_make_way")
    policy.reset(obstacles, tasks.reset()[0])
    positions, clock = np.array([[0, 0]]), []
    for _ in range(7):
        actions = policy.act(positions, tasks.goals[0])
        clock.append(int(policy._priorities[0, 0] - policy._epsilon[0, 0]))
        positions = positions + tokf.world.ACTIONS[actions]
        tasks.update(positions[None])
    # arrivals after steps 3 and 5: the robot acts at t = 3 and 5 as one just arrived
    assert clock == [1, 2, 3, 0, 1, 0, 1]


def _check_lifelong(outcome, obstacles, starts) -> None:
    """Every joint move valid, and every new goal given where and when the robot arrived."""
    paths = list(outcome.paths.swapaxes(0, 1))
    assert check_paths(obstacles, starts, None, paths) == []
    for robot, given in enumerate(outcome.goals):
        for (_, *goal), (t, *_next) in zip(given[:-1], given[1:]):
            assert outcome.paths[t, robot].tolist() == goal
        assert len(given) - 1 == outcome.goals_reached[robot]
    assert outcome.throughput == outcome.goals_reached.sum() / (len(outcome.paths) - 1)


@pytest.fixture(scope="module")
def crowd():
    """Two 10x10 cases of 10 robots: dense enough that robots meet and goals change often."""
    return random_cases(batch=2, num_agents=10, size=10, seed=3)


@pytest.mark.parametrize("name", ["pibt", LEARNED])
def test_every_joint_move_is_valid_under_every_execution_preset(name, crowd) -> None:
    obstacles, starts, goals = crowd
    for preset in preset_names():
        policy = tokf.load_policy(name, preset)
        tasks = TaskStream.generated(obstacles, goals, seed=1)
        outcomes = lifelong_rollout(policy, obstacles, starts, tasks, 24)
        for case, outcome in enumerate(outcomes):
            _check_lifelong(outcome, obstacles[case], starts[case])
        assert sum(o.goals_reached.sum() for o in outcomes) > 0, preset


@pytest.mark.parametrize(
    ("name", "execution"),
    [
        ("pibt", "pibt_make_way"),  # held fields, padded by one (PIBT's own)
        (LEARNED, "pibt_give_way_make_way_until_goal"),  # held, padded for the window
        ("tokf_sage_k3", "pibt_give_way_make_way_unstuck"),  # the execution's own fields
    ],
)
def test_a_robot_given_a_new_goal_plans_for_it(name, execution, crowd) -> None:
    obstacles, starts, goals = crowd
    policy = tokf.load_policy(name, execution)
    tasks = TaskStream.generated(obstacles, goals, seed=2)
    [outcome, _] = lifelong_rollout(policy, obstacles, starts, tasks, 20)
    assert outcome.goals_reached.sum() > 0 and (policy.goals != goals).any()
    fields = policy.fields.fields()
    fresh = distance_fields(obstacles, policy.goals)
    assert (fields == fresh).all()
    if policy.execution.swap:
        expected = swap_guides(GoalFields(obstacles, policy.goals))
        cells = obstacles[0].size
        for guide, want in zip(policy._guides, expected):
            assert guide.goals == want.goals
            for agent in range(goals.shape[1]):
                assert [guide.to_goal(agent, cell) for cell in range(cells)] == [
                    want.to_goal(agent, cell) for cell in range(cells)
                ]


@pytest.mark.parametrize("name", ["pibt", LEARNED])
def test_a_batch_equals_its_cases_run_one_by_one(name, crowd) -> None:
    # Under PIBT the policy's joint move is valid as it is: the world's shield (whose ties
    # are drawn for the whole batch) never acts, so a case moves alike alone or in a batch.
    obstacles, starts, goals = crowd
    policy = tokf.load_policy(name)
    batch = lifelong_rollout(policy, obstacles, starts, TaskStream.generated(obstacles, goals), 24)
    for case in range(len(obstacles)):
        one = slice(case, case + 1)
        tasks = TaskStream.generated(obstacles[one], goals[one])
        [alone] = lifelong_rollout(policy, obstacles[one], starts[one], tasks, 24)
        assert (alone.paths == batch[case].paths).all()
        assert [g.tolist() for g in alone.goals] == [g.tolist() for g in batch[case].goals]


class SameGoals:
    """A policy driven the lifelong way, ``act(positions, goals)``, with goals that never
    change: what a one-shot rollout sees must not change."""

    def __init__(self, policy) -> None:
        self.policy = policy

    def reset(self, obstacles, goals) -> None:
        self.policy.reset(obstacles, goals)
        self.goals = np.array(goals)

    def act(self, positions):
        actions = self.policy.act(positions, self.goals)
        self.overridden = self.policy.overridden
        return actions

    def keep(self, cases) -> bool:
        self.goals = self.goals[cases]
        return self.policy.keep(cases)


@pytest.mark.parametrize("name", ["pibt", LEARNED, "orca"])
def test_unchanged_goals_act_exactly_as_one_shot(name, crowd) -> None:
    # One-shot rollouts under every preset are guarded by test_rollout_hashes.py.
    obstacles, starts, goals = crowd
    shot = rollout(tokf.load_policy(name), obstacles, starts, goals, max_steps=30)
    same = rollout(SameGoals(tokf.load_policy(name)), obstacles, starts, goals, max_steps=30)
    for one, other in zip(shot, same):
        assert all((a == b).all() for a, b in zip(one.paths, other.paths))


def test_the_expert_refuses_lifelong_use_by_name(crowd) -> None:
    obstacles, starts, goals = crowd
    expert = tokf.load_policy("expert")
    expert.reset(obstacles, goals)
    with pytest.raises(ValueError, match="policy=expert.*policy=rhcr"):
        expert.act(starts, goals)


def test_evaluate_lifelong_writes_the_three_files_from_scen_tasks(tmp_path) -> None:
    rng = np.random.default_rng(5)
    grid = GridMap.random(12, 12, 0.1, rng)
    grid.save_movingai(tmp_path / "m.map")
    cells = np.argwhere(grid.largest_component())
    lines = cells[rng.choice(len(cells), 24, replace=False)]
    tasks = cells[rng.choice(len(cells), 24, replace=False)]
    write_scen(Instance(grid, lines, tasks), tmp_path / "m.scen", "m.map")
    out = tmp_path / "eval"
    summary = evaluate_lifelong(
        "pibt", str(tmp_path / "*.scen"), out, max_steps=20, num_agents=6, progress=False
    )
    [row] = list(csv.DictReader((out / "results.csv").open()))
    [record] = [json.loads(line) for line in (out / "rollouts.jsonl").read_text().splitlines()]
    assert row["execution"] == "argmax, pibt" and row["tasks"] == "scen"
    assert float(row["throughput"]) == summary["throughput"] == int(row["goals_reached"]) / 20
    assert summary["by_num_agents"]["6"]["cases"] == 1
    # Robot i starts at line i's start; its goals are lines i, i + 6, i + 12, i + 18 (cycled).
    assert record["starts"] == lines[:6].tolist()
    for robot, given in enumerate(record["goals"]):
        dealt = tasks[robot::6].tolist()
        assert [goal[1:] for goal in given] == [dealt[k % 4] for k in range(len(given))]
    assert len(record["paths"]) == 6 and len(record["paths"][0]) == 21


def test_evaluate_lifelong_on_a_split_draws_goals_after_each_cases_own(smoke_dataset, tmp_path):
    out = tmp_path / "eval"
    summary = evaluate_lifelong(
        LEARNED, str(smoke_dataset / "test"), out, max_steps=12, tasks_seed=4, progress=False
    )
    rows = list(csv.DictReader((out / "results.csv").open()))
    records = [json.loads(line) for line in (out / "rollouts.jsonl").read_text().splitlines()]
    assert len(rows) == len(records) == summary["cases"] == 3
    settings = {(r["tasks"], r["tasks_seed"], r["max_steps"]) for r in rows}
    assert settings == {("generated", "4", "12")}
    assert summary["execution"]["give_way"] and rows[0]["give_way"] == "True"
    assert summary["throughput"] == pytest.approx(np.mean([float(r["throughput"]) for r in rows]))
    for record in records:
        assert all(len(path) == 13 for path in record["paths"])
        assert [given[0][0] for given in record["goals"]] == [0] * len(record["goals"])
