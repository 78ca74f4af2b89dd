"""A training sweep (the list sweeper + joblib) -> tokf-zoo -> a named model, evaluated and
reported: the path the shipped models took, on the smoke data."""

from __future__ import annotations

import json
import shutil

import pytest
import torch
from support import run

from tokf.rollout.execution import Execution
from tokf.rollout.policy import load_policy, read_policy_payload
from tokf.training.zoo import export_zoo, run_relative, single_run_command, zoo_name


def test_zoo_names_and_single_run_commands():
    assert zoo_name({"graph": "none", "hops": 1}) == "cnn_only"
    assert zoo_name({"graph": "tokf_sage", "hops": 2}) == "tokf_sage_k2"
    assert zoo_name({"graph": "sage", "hops": 3}, {"cost_to_go": True}) == "sage_k3_ctg"
    config = {"experiment_name": "cpu", "threads": 1}
    assert (
        single_run_command(config, ["model=gso", "model.hops=3"])
        == "tokf-train experiment=cpu model=gso model.hops=3"
    )
    assert single_run_command(config, ["experiment=paper", "threads=2"]) == (
        "tokf-train experiment=paper"
    )
    ctg = {**config, "recipe_suffix": "-ctg"}
    assert single_run_command(ctg, ["model=sage"]) == (
        "tokf-train experiment=cpu recipe=ctg model=sage"
    )
    # what only that run needed goes; what it trains, and the folder it names, stay
    session = [
        "model=sage",
        "resume=auto",
        "logger=csv",
        "trainer.max_time=00:01:30:00",
        "trainer.enable_progress_bar=false",
        "hydra.sweep.dir=outputs/x",
        "trainer.max_epochs=3",
        "run_name=cpu-sage-k3-ft",
    ]
    assert single_run_command(config, session) == (
        "tokf-train experiment=cpu model=sage trainer.max_epochs=3 run_name=cpu-sage-k3-ft"
    )


def test_run_relative_paths():
    assert run_relative("/a/outputs/runs/r/checkpoints/best.ckpt", "/a/outputs/runs/r") == (
        "checkpoints/best.ckpt"
    )
    # a run folder moved from the machine that trained it: known by its name
    assert run_relative("/elsewhere/runs/r/checkpoints/best.ckpt", "outputs/runs/r") == (
        "checkpoints/best.ckpt"
    )
    assert run_relative("checkpoints/best.ckpt", "outputs/runs/r") == "checkpoints/best.ckpt"
    assert run_relative(None, "outputs/runs/r") is None
    with pytest.raises(ValueError, match="not inside the run folder"):
        run_relative("/a/other/best.ckpt", "outputs/runs/r")


@pytest.fixture(scope="module")
def swept(smoke_dataset, tmp_path_factory):
    """The Fig 7 sweep (SAGE and TOKF, K = 3) at smoke size, two jobs side by side."""
    root = tmp_path_factory.mktemp("zoo")
    data = root / "smoke"
    shutil.copytree(smoke_dataset, data)
    result = run(
        "tokf-train",
        "--config-dir",
        "sweeps",
        "--config-name",
        "fig7",
        "experiment=smoke",
        "logger=csv",
        f"data_dir={data}",
        f"out_dir={root}/runs/${{run_name}}",
        f"hydra.sweep.dir={root}/sweep",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return root


def test_sweep_runs_both_jobs(swept):
    assert sorted(p.name for p in (swept / "runs").iterdir()) == [
        "smoke-sage-k3",
        "smoke-tokf_sage-k3",
    ]


def test_zoo_export_evaluates_and_cards_each_model(swept):
    result = run(
        "tokf-zoo",
        f"jobs={swept}/sweep/*",
        f"out_dir={swept}/zoo",
        f"test_instances={swept}/smoke/test",
        f"eval_dir={swept}/zoo-test",
        "experiment_name=smoke",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert sorted(p.name for p in (swept / "zoo").iterdir()) == [
        "README.md",
        "sage_k3.json",
        "sage_k3.pt",
        "tokf_sage_k3.json",
        "tokf_sage_k3.pt",
    ]
    index = (swept / "zoo" / "README.md").read_text()
    assert "| `tokf_sage_k3` |" in index and "| `sage_k3` |" in index
    assert "| test set |" in index and "| smoke/test |" in index  # which set each row tested on
    card = json.loads((swept / "zoo" / "tokf_sage_k3.json").read_text())
    assert list(card) == [
        "name", "command", "execution", "run_dir", "config", "training", "history", "test"
    ]
    # as a user types it: no logger=csv, no threads=1 (the sweep's)
    assert card["command"] == (
        f"tokf-train experiment=smoke data_dir={swept}/smoke "
        f"out_dir={swept}/runs/${{run_name}} model=tokf_sage model.hops=3"
    )
    # the config as Hydra saved it: the model once, the module interpolating it
    assert card["config"]["model"]["graph"] == "tokf_sage"
    assert card["config"]["module"]["model"] == "${model}"
    assert card["run_dir"] == f"{swept}/runs/smoke-tokf_sage-k3"
    assert card["training"]["best_checkpoint"] == "checkpoints/best.ckpt"
    assert [row["epoch"] for row in card["history"]] == [0, 1]
    assert "theta/layer0/theta_towards" in card["history"][-1]
    assert card["test"]["cases"] == 3 and 0 <= card["test"]["success_rate"] <= 1
    shipped = load_policy(swept / "zoo" / "tokf_sage_k3.pt")
    assert shipped.name == "tokf_sage_k3"
    assert card["execution"] == card["test"]["execution"] == shipped.execution.to_dict()
    # the shipped file: what a rollout reads, no run summary
    assert set(read_policy_payload(swept / "zoo" / "tokf_sage_k3.pt")) <= {
        "format", "build", "state_dict", "world", "execution"
    }

    # a plain name resolves in zoo= before the shipped zoo
    result = run(
        "tokf-evaluate",
        "policy=tokf_sage_k3",
        f"zoo={swept}/zoo",
        f"instances={swept}/smoke/test",
        f"out_dir={swept}/eval/smoke/test/tokf_sage_k3",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads((swept / "eval/smoke/test/tokf_sage_k3/summary.json").read_text())
    assert summary["policy"].endswith("zoo/tokf_sage_k3.pt")

    # the report draws Figs 7-8 and Table 1 from the cards alone (no run folders)
    result = run(
        "tokf-report",
        f"eval_dir={swept}/eval",
        f"runs_dir={swept}/no-runs",
        f"zoo_dir={swept}/zoo",
        f"out_dir={swept}/report",
        "experiment_name=smoke",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    for name in ("fig7_validation_success_rate.png", "fig8_training_time.png", "table1_theta.md"):
        assert (swept / "report" / name).is_file()

    # a suffix ships a second training of the same model beside the first
    result = run("tokf-zoo", f"jobs={swept}/sweep/*", f"out_dir={swept}/zoo-long",
                 "test_instances=null", "experiment_name=smoke", "names=[sage_k3]",
                 "name_suffix=_long", "progress=false")
    assert result.returncode == 0, result.stderr[-3000:]
    assert sorted(p.name for p in (swept / "zoo-long").iterdir()) == [
        "README.md", "sage_k3_long.json", "sage_k3_long.pt"
    ]
    card = json.loads((swept / "zoo-long" / "sage_k3_long.json").read_text())
    assert card["name"] == "sage_k3_long" and "test" not in card
    assert card["training"]["shipped_checkpoint"] == "checkpoints/best.ckpt"

    # another checkpoint than the best, chosen on held-out data: its weights ship, the card says
    result = run("tokf-zoo", f"jobs={swept}/sweep/*", f"out_dir={swept}/zoo-last",
                 f"test_instances={swept}/smoke/test", f"eval_dir={swept}/zoo-last-test",
                 "experiment_name=smoke", "names=[sage_k3]", "checkpoint=last",
                 "progress=false")
    assert result.returncode == 0, result.stderr[-3000:]
    card = json.loads((swept / "zoo-last" / "sage_k3.json").read_text())
    assert card["training"]["shipped_checkpoint"] == "checkpoints/last.ckpt"
    # the card's test is of the weights that ship, not of the run's best
    tested = json.loads((swept / "zoo-last-test" / "sage_k3" / "summary.json").read_text())
    assert tested["policy"].endswith("smoke-sage-k3/checkpoints/last.ckpt")
    assert card["test"]["success_rate"] == tested["success_rate"]
    last = read_policy_payload(swept / "runs" / "smoke-sage-k3" / "checkpoints" / "last.ckpt")
    shipped = read_policy_payload(swept / "zoo-last" / "sage_k3.pt")
    assert all(torch.equal(last["state_dict"][k], v) for k, v in shipped["state_dict"].items())
    result = run("tokf-zoo", f"jobs={swept}/sweep/*", f"out_dir={swept}/zoo-none",
                 "test_instances=null", "experiment_name=smoke", "checkpoint=epoch9",
                 "progress=false")
    assert result.returncode != 0 and "has no checkpoint 'epoch9'" in result.stderr
    assert not (swept / "zoo-none").exists()  # checked before anything is written


def test_zoo_export_ships_the_chosen_execution(swept):
    best = Execution(shield="pibt", give_way=True, swap=True, make_way=True)
    export_zoo(
        f"{swept}/sweep/*",
        swept / "zoo-best",
        None,
        swept / "zoo-best-test",
        names=["sage_k3"],
        experiment="smoke",
        execution={"shield": "pibt", "give_way": True, "swap": True, "make_way": True},
    )
    card = json.loads((swept / "zoo-best" / "sage_k3.json").read_text())
    assert card["execution"] == best.to_dict()
    assert load_policy(swept / "zoo-best" / "sage_k3.pt").execution == best


def test_zoo_export_of_nothing_is_a_clear_error(tmp_path):
    result = run("tokf-zoo", f"jobs={tmp_path}/none/*", f"out_dir={tmp_path}/zoo")
    assert result.returncode == 2
    assert "no Hydra job folder matches" in result.stderr
    assert not (tmp_path / "zoo").exists()
