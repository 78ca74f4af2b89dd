"""End-to-end runs of the installed commands, as a user types them."""

from __future__ import annotations

import json
import shutil

import pytest
from support import SHARED_MAPS, run

from tokf.data.dataset import read_manifest
from tokf.world import check_paths, read_scen

SCEN = SHARED_MAPS / "random-32-32-10-random-1.scen"


def test_generate_smoke_and_export(tmp_path):
    out = tmp_path / "smoke"
    result = run(
        "tokf-generate",
        "data=smoke",
        f"out_dir={out}",
        "num_workers=2",
        "export=movingai",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr
    manifest = read_manifest(out)
    assert manifest["complete"] and manifest["seed"] == 0
    assert len(list((out / "movingai" / "test").glob("*.scen"))) == 3
    assert len(list((out / "movingai" / "train").glob("*.map"))) == 2


def test_generate_multirun_one_job_per_shard(tmp_path):
    out = tmp_path / "smoke"
    result = run(
        "tokf-generate",
        "-m",
        "data=smoke",
        f"out_dir={out}",
        "shard=0,3",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        "progress=false",
        f"hydra.sweep.dir={tmp_path / 'sweep'}",
    )
    assert result.returncode == 0, result.stderr
    assert (out / "train/shard-00000.npz").exists() and (out / "test/shard-00003.npz").exists()
    assert not (out / "train/shard-00001.npz").exists()


def test_generate_rejects_a_wrong_config_key(tmp_path):
    result = run("tokf-generate", "data=smoke", f"out_dir={tmp_path}", "num_wrkers=2")
    assert result.returncode != 0
    assert "num_wrkers" in result.stderr + result.stdout
    assert not any(tmp_path.iterdir())


@pytest.mark.skipif(not SCEN.exists(), reason="needs ../shared/maps")
def test_solve_writes_a_valid_optimal_plan(tmp_path):
    out = tmp_path / "plan.json"
    result = run("tokf-solve", f"scen_file={SCEN}", "num_agents=12", f"out={out}")
    assert result.returncode == 0, result.stderr
    plan = json.loads(out.read_text())
    assert set(plan) >= {"paths", "sum_of_costs", "makespan", "solver", "optimal", "runtime_s"}
    assert plan["solver"] == "cbs" and plan["optimal"] is True
    instance = read_scen(SCEN, 12)
    assert (
        check_paths(instance.grid.obstacles, instance.starts, instance.goals, plan["paths"]) == []
    )
    assert plan["sum_of_costs"] == sum(len(p) - 1 for p in plan["paths"])
    assert plan["makespan"] == max(len(p) - 1 for p in plan["paths"])


@pytest.mark.skipif(not SCEN.exists(), reason="needs ../shared/maps")
def test_solve_errors_are_one_clear_line_and_keep_the_old_output(tmp_path):
    out = tmp_path / "plan.json"
    out.write_text("previous result\n")
    missing = run("tokf-solve", f"scen_file={tmp_path / 'nope.scen'}", "num_agents=3", f"out={out}")
    assert missing.returncode == 2 and "scenario file not found" in missing.stderr
    too_many = run("tokf-solve", f"scen_file={SCEN}", "num_agents=5000", f"out={out}")
    assert too_many.returncode == 2 and "has only 461" in too_many.stderr
    broken = tmp_path / "broken.scen"
    shutil.copy(SHARED_MAPS / "random-32-32-10.map", tmp_path / "random-32-32-10.map")
    lines = SCEN.read_text().splitlines()
    broken.write_text("\n".join([*lines[:3], "3\trandom-32-32-10.map\t32\t32\tx", *lines[3:6]]))
    malformed = run("tokf-solve", f"scen_file={broken}", "num_agents=4", f"out={out}")
    assert malformed.returncode == 2 and f"{broken}:4" in malformed.stderr
    hopeless = run(
        "tokf-solve", f"scen_file={SCEN}", "num_agents=200", "time_limit=0.5", f"out={out}"
    )
    assert hopeless.returncode == 2 and "unsolved within" in hopeless.stderr
    assert out.read_text() == "previous result\n"


def test_animate_and_report_errors_are_one_clear_line(tmp_path):
    missing = run("tokf-animate", f"eval_dir={tmp_path / 'nowhere'}")
    assert missing.returncode == 2 and "nowhere" in missing.stderr
    assert "Traceback" not in missing.stderr
    typo = run("tokf-report", "agent_data=demo", f"out_dir={tmp_path / 'report'}")
    assert typo.returncode != 0 and "agent_data" in typo.stderr
    assert not (tmp_path / "report").exists()


def test_generate_into_a_file_is_one_clear_line_and_keeps_the_file(tmp_path):
    target = tmp_path / "notes.txt"
    target.write_text("keep me\n")
    for out_dir in (target, target / "inner"):
        result = run("tokf-generate", "data=smoke", f"out_dir={out_dir}", "progress=false")
        assert result.returncode == 2
        assert "is a file, not a folder" in result.stderr and "Traceback" not in result.stderr
    assert target.read_text() == "keep me\n"


def test_evaluate_with_li_protocol_and_an_execution(tmp_path, smoke_dataset):
    out = tmp_path / "li"
    result = run(
        "tokf-evaluate",
        "policy=tokf_sage_k1",
        f"instances={smoke_dataset}/test",
        "protocol=li",
        "execution=sample_pibt",
        f"out_dir={out}",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["protocol"] == "li"
    assert summary["execution"] == {
        "action_selection": "sample", "shield": "pibt", "temperature": 1.0, "seed": 0,
        "stuck_steps": 0, "stuck_ranking": "sample", "stuck_until_goal": False,
        "hold_goal": False, "give_way": False, "swap": False, "make_way": False,
        "distance_weight": 0.0,
        "repair_after": 0, "progress_priority": 0.0, "traffic_weight": 0.0,
        "traffic_local": False,
        "traffic_window": 0,
        "traffic_blocks": 0,
        "highway_weight": 0.0,
    }
    assert summary["success_rate"] == summary["success_rate_latched"]
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:10] == ["case_id", "map", "num_agents", "success", "flowtime",
                           "flowtime_opt", "makespan", "makespan_opt", "shielded_moves",
                           "runtime_s"]
    assert {"success_latched", "protocol", "action_selection", "shield"} <= set(header)
    # Li's horizon: 10 robots -> 2 (T* + 1)
    import csv

    for row in csv.DictReader((out / "results.csv").open()):
        assert int(row["max_steps"]) == 2 * (int(row["makespan_opt"]) + 1)


def test_evaluate_rejects_a_bad_protocol_or_execution(tmp_path, smoke_dataset):
    for override, message in (("protocol=lee", "protocol"), ("execution.shield=magic", "shield")):
        result = run("tokf-evaluate", "policy=pibt", f"instances={smoke_dataset}/test",
                     override, f"out_dir={tmp_path}", "progress=false")
        assert result.returncode == 2 and message in result.stderr, result.stderr


@pytest.mark.parametrize("policy", ["pibt", "rhcr"])
def test_evaluate_lifelong_on_a_split(smoke_dataset, tmp_path, policy):
    out = tmp_path / policy
    result = run(
        "tokf-evaluate",
        "mode=lifelong",
        f"policy={policy}",
        f"instances={smoke_dataset / 'test'}",
        "max_steps=30",
        f"out_dir={out}",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases"] == 3 and summary["throughput"] > 0
    assert "success_rate" not in summary  # no success in lifelong mode
    rows = (out / "rollouts.jsonl").read_text().splitlines()
    assert len(rows) == 3 and "goals" in json.loads(rows[0])


def test_evaluate_takes_rhcrs_settings_and_names_them(smoke_dataset, tmp_path):
    out = tmp_path / "w6"
    common = ("mode=lifelong", f"instances={smoke_dataset / 'test'}", "max_steps=12",
              "progress=false")  # fmt: skip
    result = run("tokf-evaluate", "policy=rhcr", "rhcr.window=6", "rhcr.horizon=3",
                 f"out_dir={out}", *common)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "summary.json").read_text())["policy"] == "rhcr-window6-horizon3"
    result = run("tokf-evaluate", "policy=pibt", "rhcr.window=6", f"out_dir={tmp_path / 'p'}",
                 *common)  # fmt: skip
    assert result.returncode == 2 and "policy=rhcr's" in result.stderr
    assert not (tmp_path / "p").exists()


def test_evaluate_rejects_an_unknown_mode(smoke_dataset, tmp_path):
    result = run(
        "tokf-evaluate", "mode=forever", "policy=pibt",
        f"instances={smoke_dataset / 'test'}", f"out_dir={tmp_path / 'x'}",
    )  # fmt: skip
    assert result.returncode == 2 and "mode must be oneshot or lifelong" in result.stderr
    assert not (tmp_path / "x").exists()
