"""The League of Robot Runners suite: problems the tests write (an 8x8 floor, a few robots),
the round robin, the one-second rule, the competition's output replayed, resumption, every bad
input, and a smoke run of the real I-04."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from support import REPO, run

from tokf.world import InvalidInstanceError
from tokf.world.lifelong import TaskStream
from tokf.world.lorr import read_problem, replay_output
from tokf.world.paths import check_turning_actions

ROUND = REPO.parent / "shared" / "lorr" / "2023-main-round"
FLOOR = [
    "........",
    "..@@....",
    "........",
    "....@...",
    "........",
    ".@......",
    "........",
    "...E.S..",
]


def write_problem(
    folder: Path, starts=(0, 9, 18, 27), tasks=(7, 56, 63, 20, 45, 33, 2), **spec
) -> Path:
    """An 8x8 floor with robots on ``starts`` and a task pool (linear cell indices)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "floor.map").write_text(
        "type octile\nheight 8\nwidth 8\nmap\n" + "\n".join(FLOOR) + "\n"
    )
    (folder / "floor.agents").write_text(f"{len(starts)}\n" + "".join(f"{s}\n" for s in starts))
    (folder / "floor.tasks").write_text(f"{len(tasks)}\n" + "".join(f"{t}\n" for t in tasks))
    problem = {
        "mapFile": "floor.map",
        "agentFile": "floor.agents",
        "taskFile": "floor.tasks",
        "teamSize": len(starts),
        "numTasksReveal": 1,
        "taskAssignmentStrategy": "roundrobin",
        **spec,
    }
    path = folder / "floor.json"
    path.write_text(json.dumps(problem))
    return path


def suite(problem: Path, **options) -> dict:
    return {
        "kind": "lorr",
        "name": "lorr_test",
        "root": str(problem.parent),
        "problems": [str(problem)],
        "steps": 60,
        "step_time_limit": None,
        **options,
    }


def test_reads_a_problem(tmp_path):
    problem = read_problem(write_problem(tmp_path))
    assert problem.team_size == 4
    assert problem.starts.tolist() == [[0, 0], [1, 1], [2, 2], [3, 3]]
    assert problem.pool[:2].tolist() == [[0, 7], [7, 0]]
    assert not problem.obstacles[7, 3] and not problem.obstacles[7, 5]  # E and S are free


def test_round_robin_deals_line_j_n_plus_k():
    pool = np.arange(7)[:, None].repeat(2, 1)  # line i is cell (i, i)
    tasks = TaskStream.round_robin(pool, 3)
    assert tasks.reset()[0, :, 0].tolist() == [0, 1, 2]
    assert tasks.upcoming(0, 3)[:, :, 0].tolist() == [[3, 6, 2], [4, 0, 3], [5, 1, 4]]
    for expected in (3, 6, 2, 5):  # robot 0 arrives again and again: (j * 3 + 0) mod 7
        arrived = tasks.update(tasks.goals.copy())
        assert arrived.all() and tasks.goals[0, 0, 0] == expected
    assert tasks.task_index()[0].tolist() == [5, 6, 0]


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(tasks=(7, 64)), "floor.tasks:3: cell 64 is off the 8x8 map"),
        (dict(starts=(0, 10)), r"floor.agents:3: agent cell 10 \(row 1, col 2\) is on an obstacle"),
        (dict(tasks=(7, 11)), "floor.tasks:3: task cell 11 .* is on an obstacle"),
        (dict(starts=(0, 9, 0)), "floor.agents:4: robots 0 and 2 share the start cell 0"),
        (dict(taskAssignmentStrategy="greedy"), "taskAssignmentStrategy 'greedy' is not one"),
        (dict(teamSize=9), "teamSize is 9, the file has 4 starts"),
        (dict(mapFile="nowhere.map"), "map file not found"),
    ],
)
def test_bad_problems_name_the_problem_and_write_nothing(tmp_path, change, message):
    from tokf.rollout.pibt import PibtPolicy
    from tokf.suites.lorr import evaluate_lorr

    change = dict(change)
    files = {key: change.pop(key) for key in ("starts", "tasks") if key in change}
    path = write_problem(tmp_path / "in", **files, **change)
    out = tmp_path / "out"
    with pytest.raises((InvalidInstanceError, FileNotFoundError), match=message):
        evaluate_lorr("pibt", PibtPolicy(), suite(path), out)
    assert not out.exists()


def test_runs_writes_the_competitions_output_and_replays_it(tmp_path):
    from tokf.rollout.pibt import PibtPolicy
    from tokf.suites.lorr import evaluate_lorr

    path = write_problem(tmp_path / "in")
    summary = evaluate_lorr("pibt", PibtPolicy(), suite(path), tmp_path / "out", progress=False)
    row = summary["instances"]["floor"]
    assert row["errands"] > 0 and row["invalid_steps"] == 0 and row["best_known_ratio"] == ""
    output = json.loads((tmp_path / "out" / "floor.output.json").read_text())
    assert output["actionModel"] == "MAPF_T" and output["AllValid"] == "Yes"
    assert output["start"][1] == [1, 1, "E"] and output["teamSize"] == 4
    paths = [path.split(",") for path in output["actualPaths"]]
    assert all(len(p) == 60 and set(p) <= set("FRCW") for p in paths)
    assert output["numTaskFinished"] == row["errands"]
    finished = [e for robot in output["events"] for e in robot if e[2] == "finished"]
    assert len(finished) == row["errands"]
    assert replay_output(read_problem(path), output) == {
        "steps": 60,
        "errands": row["errands"],
        "invalid_steps": 0,
    }
    for name in ("results.csv", "rollouts.jsonl", "summary.json", "suite.md"):
        assert (tmp_path / "out" / name).is_file()


def test_four_connected_runs_too(tmp_path):
    from tokf.rollout.pibt import PibtPolicy
    from tokf.suites.lorr import evaluate_lorr

    path = write_problem(tmp_path / "in")
    spec = suite(path, action_model="four_connected")
    summary = evaluate_lorr("pibt", PibtPolicy(), spec, tmp_path / "out", progress=False)
    output = json.loads((tmp_path / "out" / "floor.output.json").read_text())
    assert output["actionModel"] == "MAPF"
    assert replay_output(read_problem(path), output)["errands"] == summary["errands"] > 0
    assert "not comparable" in (tmp_path / "out" / "suite.md").read_text()


class SleepingPlanner:
    """Waits, slowly: every decision runs over the step's time limit."""

    plans_turning = True

    def reset(self, obstacles, goals):
        pass

    def act(self, positions, goals, orientations=None):
        time.sleep(0.02)
        return np.zeros(positions.shape[:2], dtype=np.int64)  # forward, were it in time


def test_a_late_decision_has_every_robot_wait(tmp_path):
    from tokf.suites.lorr import evaluate_lorr

    path = write_problem(tmp_path / "in")
    spec = suite(path, steps=5, step_time_limit=0.01)
    summary = evaluate_lorr("sleeper", SleepingPlanner(), spec, tmp_path / "out", progress=False)
    row = summary["instances"]["floor"]
    assert row["steps_over_limit"] == 5 and row["errands"] == 0 and row["step_time_p99_s"] > 0.01
    output = json.loads((tmp_path / "out" / "floor.output.json").read_text())
    assert set(output["actualPaths"][0].split(",")) == {"W"}
    assert set(output["plannerPaths"][0].split(",")) == {"T"}


def test_an_invalid_joint_action_is_replaced_by_waits_and_reported(tmp_path):
    from tokf.suites.lorr import evaluate_lorr

    class IntoTheWall(SleepingPlanner):
        def act(self, positions, goals, orientations=None):
            return np.zeros(positions.shape[:2], dtype=np.int64)  # all forward, east

    path = write_problem(tmp_path / "in", starts=(7, 0))  # robot 0 faces the east edge
    summary = evaluate_lorr(
        "wall", IntoTheWall(), suite(path, steps=3), tmp_path / "out", progress=False
    )
    assert summary["instances"]["floor"]["invalid_steps"] == 3
    output = json.loads((tmp_path / "out" / "floor.output.json").read_text())
    assert output["AllValid"] == "No" and output["errors"][0][2] == 1


def test_resume_keeps_finished_instances_and_reruns_the_rest(tmp_path):
    from tokf.rollout.pibt import PibtPolicy
    from tokf.suites.lorr import evaluate_lorr

    first = write_problem(tmp_path / "a")
    second = write_problem(tmp_path / "b", starts=(1, 2))
    spec = suite(first, problems=[str(first), str(second)])
    out = tmp_path / "out"
    evaluate_lorr("pibt", PibtPolicy(), {**spec, "problems": [str(first)]}, out, progress=False)
    kept = (out / "instances" / "floor.json").stat().st_mtime_ns
    # the second problem has the same stem: give it its own name
    renamed = second.with_name("other.json")
    second.rename(renamed)
    spec["problems"] = [str(first), str(renamed)]
    summary = evaluate_lorr("pibt", PibtPolicy(), spec, out, resume=[out], progress=False)
    assert (out / "instances" / "floor.json").stat().st_mtime_ns == kept
    assert set(summary["instances"]) == {"floor", "other"}
    # other settings: nothing is kept
    summary = evaluate_lorr(
        "pibt", PibtPolicy(), {**spec, "steps": 30}, out, resume=[out], progress=False
    )
    assert all(row["steps"] == 30 for row in summary["instances"].values())


def test_lifelong_scen_tasks_may_repeat_cells(tmp_path):
    from tokf.rollout.lifelong import cases_from_scen_tasks

    (tmp_path / "floor.map").write_text("type octile\nheight 8\nwidth 8\nmap\n" + "\n".join(FLOOR))
    lines = ["version 1"] + [
        f"0\tfloor.map\t8\t8\t{sx}\t{sy}\t{gx}\t{gy}\t0"
        for sx, sy, gx, gy in [
            (0, 0, 7, 0),
            (0, 2, 7, 0),
            (7, 0, 0, 0),
            (0, 0, 7, 0),
        ]  # starts and goals repeat
    ]
    (tmp_path / "tasks.scen").write_text("\n".join(lines) + "\n")
    case = cases_from_scen_tasks(str(tmp_path / "tasks.scen"), 2)[0]
    assert case.starts.tolist() == [[0, 0], [2, 0]]
    assert [goals.tolist() for goals in case.sequences] == [[[0, 7], [0, 0]], [[0, 7], [0, 7]]]
    lines[2] = "0\tfloor.map\t8\t8\t0\t0\t7\t0\t0"  # both robots on one start: still refused
    (tmp_path / "tasks.scen").write_text("\n".join(lines) + "\n")
    with pytest.raises(InvalidInstanceError, match="tasks.scen:3: robots 0 and 1 share the start"):
        cases_from_scen_tasks(str(tmp_path / "tasks.scen"), 2)


@pytest.mark.skipif(not ROUND.is_dir(), reason="needs ../shared/lorr")
def test_suite_smoke_on_i04(tmp_path):
    out = tmp_path / "i04"
    result = run(
        "tokf-evaluate",
        "suite=lorr2023",
        "policy=pibt",
        "suite.instances=[I-04]",
        "suite.steps=5",
        f"out_dir={out}",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr
    row = json.loads((out / "summary.json").read_text())["instances"]["I-04"]
    assert row["num_agents"] == 100 and row["steps"] == 5 and row["invalid_steps"] == 0
    assert row["best_known_ratio"] == ""  # fewer steps than the simulation time: no ratio
    assert (out / "MR23-I-04.output.json").is_file()
    result = run(
        "tokf-evaluate",
        "suite=lorr2023",
        "policy=pibt",
        "suite.instances=[I-99]",
        f"out_dir={tmp_path / 'none'}",
    )
    assert result.returncode == 2 and "no instance ['I-99']" in result.stderr


@pytest.mark.parametrize("execution", ["pibt_distance", "pibt_give_way_make_way_until_goal"])
def test_a_learned_planner_drives_turning_robots(tmp_path, execution):
    from tokf.rollout.policy import load_policy
    from tokf.suites.lorr import run_problem

    problem = read_problem(write_problem(tmp_path))
    run = run_problem(load_policy("tokf_sage_k3_ctg_mixed", execution), problem, 40)
    assert run.invalid_steps == 0 and run.errands > 0
    assert check_turning_actions(problem.obstacles, problem.starts, run.executed) == []
    document = {"actionModel": "MAPF_T", "actualPaths": [
        ",".join("FRCW"[a] for a in robot) for robot in run.executed.T]}
    assert replay_output(problem, document)["errands"] == run.errands


def test_a_naive_shield_cannot_drive_turning_robots(tmp_path):
    from tokf.rollout.policy import load_policy
    from tokf.suites.lorr import run_problem

    problem = read_problem(write_problem(tmp_path))
    with pytest.raises(ValueError, match="turning robots need shield=pibt"):
        run_problem(load_policy("tokf_sage_k3_ctg_mixed", "paper"), problem, 2)


def test_four_connected_runs_as_tokfs_lifelong_world(tmp_path):
    from tokf.rollout.lifelong import lifelong_rollout
    from tokf.rollout.pibt import PibtPolicy
    from tokf.suites.lorr import run_problem

    problem = read_problem(write_problem(tmp_path))
    run = run_problem(PibtPolicy(), problem, 50, "four_connected", None)
    tasks = TaskStream.round_robin(problem.pool, problem.team_size)
    outcome = lifelong_rollout(PibtPolicy(), problem.obstacles, problem.starts[None], tasks, 50)[0]
    assert run.errands == int(outcome.goals_reached.sum()) > 0
