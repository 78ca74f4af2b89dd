"""Local repair (``Execution.repair_after``): a neighbourhood's windowed PBS where PIBT loops."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from support import random_cases

from tokf.rollout.execution import Execution, preset
from tokf.rollout.lifelong import lifelong_rollout
from tokf.rollout.policy import load_policy
from tokf.rollout.rollout import rollout
from tokf.world import check_paths
from tokf.world.lifelong import TaskStream

KNOT = Path(__file__).parent / "data" / "maze_knot.json"
UNTIL_GOAL = preset("pibt_give_way_make_way_until_goal")


def knot():
    """A 19x17 POGEMA maze where PIBT with swap, make way and until-goal goes round for ever:
    two robots head-on in a one-cell corridor, 62 of 64 on their goals (``source`` in the
    file says where it is from)."""
    state = json.loads(KNOT.read_text())
    obstacles = np.array([[ch == "#" for ch in row] for row in state["map_rows"]])
    return obstacles[None], np.array(state["positions"])[None], np.array(state["goals"])[None]


def test_a_knot_pibt_cannot_untie_is_untied_by_its_neighbourhood_plan() -> None:
    obstacles, positions, goals = knot()
    plain = rollout(load_policy("no_learning", UNTIL_GOAL), obstacles, positions, goals, 128)[0]
    assert not plain.success  # 128 more steps change nothing
    policy = load_policy("no_learning", {**UNTIL_GOAL, "repair_after": 8})
    repaired = rollout(policy, obstacles, positions, goals, 128)[0]
    assert repaired.success and repaired.steps <= 8 + 16 + 4
    assert policy._repair.repairs >= 1 and policy._repair.failed == 0
    assert check_paths(obstacles[0], positions[0], goals[0], repaired.paths) == []


def test_repairs_keep_every_joint_move_valid_in_crowds() -> None:
    maps, starts, goals = random_cases(batch=3, num_agents=40, size=12, seed=3)
    policy = load_policy("no_learning", {**UNTIL_GOAL, "repair_after": 2})
    outcomes = rollout(policy, maps, starts, goals, max_steps=np.full(3, 60))
    assert policy._repair.repairs > 0  # a short wait in a crowd triggers repairs
    for case, outcome in enumerate(outcomes):
        assert check_paths(maps[case], starts[case], None, outcome.paths) == []


def test_where_nobody_waits_long_repair_changes_no_move() -> None:
    maps, starts, goals = random_cases(batch=3, num_agents=6, size=12, seed=5)
    plain = rollout(load_policy("no_learning", UNTIL_GOAL), maps, starts, goals, 60)
    policy = load_policy("no_learning", {**UNTIL_GOAL, "repair_after": 60})
    repaired = rollout(policy, maps, starts, goals, 60)
    assert policy._repair.repairs == 0
    for a, b in zip(plain, repaired):
        assert all(np.array_equal(p, q) for p, q in zip(a.paths, b.paths))


def test_lifelong_robots_given_new_goals_leave_their_plans() -> None:
    maps, starts, goals = random_cases(batch=2, num_agents=30, size=10, seed=2)
    tasks = TaskStream.generated(maps, goals, seed=[0, 1])
    policy = load_policy("no_learning", {**UNTIL_GOAL, "repair_after": 2})
    outcomes = lifelong_rollout(policy, maps, starts, tasks, 64)
    assert policy._repair.repairs > 0
    for case, outcome in enumerate(outcomes):
        assert outcome.throughput > 0
        paths = list(outcome.paths.transpose(1, 0, 2))
        assert check_paths(maps[case], starts[case], None, paths) == []


def test_the_label_says_repair() -> None:
    execution = Execution.from_dict({**UNTIL_GOAL, "repair_after": 32})
    assert execution.label().endswith("repair 32")


def test_dropping_finished_cases_changes_no_repaired_move(monkeypatch) -> None:
    maps, starts, goals = random_cases(batch=4, num_agents=40, size=12, seed=6)
    horizons = np.array([6, 60, 20, 60])  # cases stop at different steps: they get dropped
    policy = load_policy("no_learning", {**UNTIL_GOAL, "repair_after": 2})
    dropped = rollout(policy, maps, starts, goals, horizons)
    assert policy._repair.repairs > 0
    monkeypatch.setattr(type(policy), "keep", lambda self, cases: False)
    kept = rollout(policy, maps, starts, goals, horizons)
    for a, b in zip(dropped, kept):
        assert all(np.array_equal(p, q) for p, q in zip(a.paths, b.paths))
