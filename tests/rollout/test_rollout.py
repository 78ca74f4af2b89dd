"""Decentralized rollout, metrics and the policy API."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from tokf.rollout.evaluate import (
    RESULT_COLUMNS,
    cases_from_scen,
    cases_from_split,
    expert_for,
    result_rows,
    run_cases,
    summarize,
    write_outputs,
)
from tokf.rollout.policy import ExpertPolicy, load_policy
from tokf.rollout.rollout import rollout
from tokf.world import IDLE, GridMap, Instance, sample_instance, write_scen
from tokf.world.grid import write_map


def independent_violations(obstacles, paths) -> list[str]:
    """The rules of SPEC §1, checked with plain loops and sets (no tokf code)."""
    joint = [list(map(tuple, np.asarray(p).tolist())) for p in paths]
    horizon = max(len(p) for p in joint)
    at = [[p[min(t, len(p) - 1)] for p in joint] for t in range(horizon)]
    problems = []
    for t in range(horizon):
        if len(set(at[t])) != len(at[t]):
            problems.append(f"vertex conflict at {t}")
        for cell in at[t]:
            if not (0 <= cell[0] < obstacles.shape[0] and 0 <= cell[1] < obstacles.shape[1]):
                problems.append(f"off the map at {t}")
            elif obstacles[cell]:
                problems.append(f"obstacle at {t}")
        if t:
            for i, (a, b) in enumerate(zip(at[t - 1], at[t])):
                if abs(a[0] - b[0]) + abs(a[1] - b[1]) > 1:
                    problems.append(f"jump at {t}")
                for j in range(i + 1, len(at[t])):
                    if a != b and at[t - 1][j] == b and at[t][j] == a:
                        problems.append(f"swap at {t}")
    return problems


class IdlePolicy:
    def reset(self, obstacles, goals):
        self.goals = goals

    def act(self, positions):
        return np.full(positions.shape[:-1], IDLE)


class RandomPolicy:
    def __init__(self, seed=0):
        self.rng = np.random.default_rng(seed)

    def reset(self, obstacles, goals):
        pass

    def act(self, positions):
        return self.rng.integers(0, 5, positions.shape[:-1])


def test_expert_replay_is_perfect(smoke_dataset):
    cases = cases_from_split(smoke_dataset / "test")
    outcomes = run_cases(expert_for(cases), cases, batch_size=2, progress=False)
    rows = result_rows(cases, outcomes)
    summary = summarize(rows)
    assert summary["success_rate"] == 1.0 and summary["flowtime_increase"] == 0.0
    assert summary["flowtime_increase_all"] == 0.0
    # data=smoke's expert is CBS: every reference optimal, none bounded
    assert all(r["reference_optimal"] is True and r["reference_bound"] == 1.0 for r in rows)
    assert summary["flowtime_increase_optimal"] == 0.0
    assert summary["flowtime_increase_bounded"] is None
    assert summary["reference_optimal_share"] == 1.0 and summary["reference_bound_max"] == 1.0
    for case, outcome in zip(cases, outcomes):
        assert outcome.steps == case.makespan_opt and outcome.shielded_moves == 0
        assert independent_violations(case.obstacles, outcome.paths) == []


def test_expert_policy_plans_by_itself_single_case_api(smoke_dataset):
    case = cases_from_split(smoke_dataset / "valid")[0]
    policy = ExpertPolicy()
    policy.reset(case.obstacles, case.goals)  # one case: no batch axis
    positions = case.starts.copy()
    for _ in range(case.makespan_opt):
        actions = policy.act(positions)
        assert actions.shape == (case.num_agents,)
        positions = positions + np.array([[-1, 0], [0, -1], [1, 0], [0, 1], [0, 0]])[actions]
    assert np.array_equal(positions, case.goals)


def test_random_rollouts_obey_the_rules_and_fail_honestly(smoke_dataset):
    cases = cases_from_split(smoke_dataset / "train")
    outcomes = run_cases(RandomPolicy(), cases, batch_size=4, progress=False)
    for case, outcome in zip(cases, outcomes):
        assert independent_violations(case.obstacles, outcome.paths) == []
        assert len(outcome.paths[0]) == outcome.steps + 1 <= case.max_steps + 1
    rows = result_rows(cases, outcomes)
    assert all(r["success"] == (r["agents_on_goal"] == r["num_agents"]) for r in rows)
    assert sum(o.shielded_moves for o in outcomes) > 0


def test_standing_still_is_a_deadlock_charged_t_max():
    grid = GridMap.from_rows(["....", "....", "...."])
    starts = np.array([[[0, 0], [2, 3]]])
    goals = np.array([[[0, 0], [0, 3]]])  # agent 0 starts on its goal
    (outcome,) = rollout(IdlePolicy(), grid.obstacles, starts, goals, max_steps=np.array([6]))
    assert not outcome.success and outcome.deadlock and outcome.steps == 6
    assert outcome.agents_on_goal == 1
    assert outcome.flowtime == 0 + 6  # agent 0 home from t = 0; agent 1 charged T_max


def test_write_outputs_files(smoke_dataset, tmp_path):
    cases = cases_from_split(smoke_dataset / "test")
    outcomes = run_cases(expert_for(cases), cases, progress=False)
    summary = write_outputs(tmp_path, cases, outcomes)
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:10] == [
        "case_id",
        "map",
        "num_agents",
        "success",
        "flowtime",
        "flowtime_opt",
        "makespan",
        "makespan_opt",
        "shielded_moves",
        "runtime_s",
    ]
    assert header[-2:] == ["reference_optimal", "reference_bound"] == list(RESULT_COLUMNS[-2:])
    lines = [json.loads(line) for line in (tmp_path / "rollouts.jsonl").read_text().splitlines()]
    assert len(lines) == len(cases)
    assert set(lines[0]) == {"case_id", "map_file", "map_rows", "starts", "goals", "paths"}
    assert json.loads((tmp_path / "summary.json").read_text())["cases"] == summary["cases"] == 3


def write_instance(instance: Instance, folder, name: str) -> str:
    folder.mkdir(parents=True, exist_ok=True)
    write_map(instance.grid.obstacles, folder / f"{name}.map")
    write_scen(instance, folder / f"{name}.scen", f"{name}.map")
    return str(folder / f"{name}.scen")


def test_references_say_whether_they_are_optimal_and_the_summary_splits(tmp_path, monkeypatch):
    import tokf.expert

    # Thirty robots on 20x20 where CBS needs 11 nodes: a budget of 5 makes it give up, and
    # ECBS (3 nodes) plans the reference; two robots that never meet: CBS's root is optimal.
    rng = np.random.default_rng(3)
    crowded = sample_instance(GridMap.random(20, 20, 0.1, rng), 30, rng)
    apart = Instance(
        GridMap.from_rows("....\n....\n...."),
        np.array([[0, 0], [2, 0]]),
        np.array([[0, 3], [2, 3]]),
    )
    monkeypatch.setattr(tokf.expert, "cbs_node_budget", lambda agents, time_limit: 5)
    bounded = cases_from_scen(
        write_instance(crowded, tmp_path / "a", "crowded"), 30, "auto", progress=False
    )
    optimal = cases_from_scen(
        write_instance(apart, tmp_path / "b", "apart"), 2, "auto", progress=False
    )
    cases = optimal + bounded
    assert [c.reference_solver for c in cases] == ["cbs", "ecbs"]
    policy = load_policy("pibt")
    outcomes = run_cases(policy, cases, batch_size=1, progress=False)
    rows = result_rows(cases, outcomes)
    assert [r["reference_optimal"] for r in rows] == [True, False]
    assert rows[0]["reference_bound"] == 1.0
    # ECBS's plan is within its weight of the optimum, and within its ratio to the lower bound
    # CBS proved before giving up (tighter)
    assert 1.0 < rows[1]["reference_bound"] <= 1.1
    assert (
        rows[1]["flowtime_opt"]
        <= rows[1]["reference_bound"] * tokf.expert.solve(crowded).sum_of_costs
    )
    summary = summarize(rows)
    increase = [(r["flowtime"] - r["flowtime_opt"]) / r["flowtime_opt"] for r in rows]
    assert all(r["success"] for r in rows)
    assert summary["flowtime_increase"] == pytest.approx(np.mean(increase))
    assert summary["flowtime_increase_optimal"] == pytest.approx(increase[0])
    assert summary["flowtime_increase_bounded"] == pytest.approx(increase[1])
    assert summary["reference_optimal_share"] == 0.5
    assert summary["reference_bound_max"] == rows[1]["reference_bound"]
    # rows without the columns (older results) count in neither split
    old = [{k: v for k, v in r.items() if not k.startswith("reference_")} for r in rows]
    assert summarize(old)["flowtime_increase_optimal"] is None
    assert summarize(old)["reference_optimal_share"] is None
    assert summarize(old)["flowtime_increase"] == summary["flowtime_increase"]


def test_load_policy_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="checkpoint not found"):
        load_policy(tmp_path / "missing.ckpt")
    with pytest.raises(FileNotFoundError, match="no shipped policy named 'nonesuch'"):
        load_policy("nonesuch")
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a tokf policy"):
        load_policy(junk)


def test_policy_api_needs_no_lightning_hydra_or_wandb(tmp_path):
    from tokf.models.policy import build_policy
    from tokf.rollout.policy import save_policy_file

    build = {"graph": "tokf_sage", "hops": 2}
    save_policy_file(
        tmp_path / "p.pt",
        build,
        build_policy(**build).state_dict(),
        {"obs_radius": 5, "comm_radius": 7.0},
    )
    script = f"""
import sys, numpy as np, tokf
policy = tokf.load_policy({str(tmp_path / "p.pt")!r})
obstacles = np.zeros((12, 12), bool)
policy.reset(obstacles, np.array([[0, 0], [5, 5], [11, 11]]))
actions = policy.act(np.array([[3, 3], [6, 6], [9, 9]]))
assert actions.shape == (3,) and all(0 <= a < 5 for a in actions), actions
heavy = sorted(m for m in ("lightning", "pytorch_lightning", "hydra", "wandb", "omegaconf")
               if m in sys.modules)
assert not heavy, heavy
"""
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
