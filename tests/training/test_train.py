"""End-to-end: tokf-train on the smoke data, resume, then tokf-evaluate the checkpoint."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest
import torch
from support import REPO, run

from tokf.rollout.policy import load_policy, read_policy_payload


@pytest.fixture(scope="module")
def smoke_data_dir(smoke_dataset, tmp_path_factory):
    folder = tmp_path_factory.mktemp("train") / "smoke"
    shutil.copytree(smoke_dataset, folder)
    return folder


@pytest.mark.parametrize("model", ["cnn_only", "gso", "sage", "tokf_sage", "gat", "sage+intent"])
def test_every_model_trains_and_evaluates(model, smoke_data_dir, tmp_path):
    model, _, intent = model.partition("+")  # +intent: with the intent round (tokf.models.intent)
    out = tmp_path / "run"
    result = run(
        "tokf-train",
        "experiment=smoke",
        f"model={model}",
        "logger=csv",
        f"data_dir={smoke_data_dir}",
        f"out_dir={out}",
        "model.hops=2",
        f"model.intent_round={bool(intent)}",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    checkpoints = sorted(p.name for p in (out / "checkpoints").iterdir())
    assert checkpoints == ["best.ckpt", "last.ckpt"]  # no '=' in the names
    summary = json.loads((out / "run.json").read_text())
    assert summary["epochs"] == 2 and 0 <= summary["best_val_success_rate"] <= 1
    if model == "tokf_sage":
        assert set(summary["thetas"]) == {"layer0/theta_towards", "layer0/theta_backwards"}
    payload = read_policy_payload(out / "checkpoints" / "best.ckpt")
    assert payload["build"]["graph"] == {"cnn_only": "none"}.get(model, model)
    assert payload["build"]["intent_round"] == bool(intent)
    assert any(key.startswith("intent.") for key in payload["state_dict"]) == bool(intent)

    evaluation = tmp_path / "eval"
    result = run(
        "tokf-evaluate",
        f"policy={out / 'checkpoints' / 'best.ckpt'}",
        f"instances={smoke_data_dir / 'test'}",
        f"out_dir={evaluation}",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert json.loads((evaluation / "summary.json").read_text())["cases"] == 3
    if model == "tokf_sage":  # neighbour sampling at evaluation, instead of all neighbours
        result = run("tokf-evaluate", f"policy={out / 'policy.pt'}", "sampling=sample",
                     f"instances={smoke_data_dir / 'test'}", f"out_dir={evaluation}",
                     "progress=false")
        assert result.returncode == 0, result.stderr[-3000:]
        summary = json.loads((evaluation / "summary.json").read_text())
        assert summary["eval_sampling"] == "sample"


def test_resume_continues_from_last_checkpoint(smoke_data_dir, tmp_path):
    out = tmp_path / "run"
    common = [
        "experiment=smoke",
        "model=sage",
        "logger=csv",
        f"data_dir={smoke_data_dir}",
        f"out_dir={out}",
        "online_expert=false",
    ]
    assert run("tokf-train", *common, "trainer.max_epochs=1").returncode == 0
    resumed = run("tokf-train", *common, "trainer.max_epochs=2", "resume=true")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert "Restored all states" in resumed.stderr
    assert json.loads((out / "run.json").read_text())["epochs"] == 2
    # last.ckpt is the newest epoch even when the best one did not change
    last = torch.load(out / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert last["epoch"] == 1
    policy = load_policy(out / "policy.pt")
    assert sum(p.numel() for p in policy.model.parameters()) > 0


def test_wandb_logger_runs_offline(smoke_data_dir, tmp_path):
    out = tmp_path / "run"
    result = run(
        "tokf-train",
        "experiment=smoke",
        "model=tokf_sage",
        "model.hops=1",
        f"data_dir={smoke_data_dir}",
        f"out_dir={out}",
        "trainer.max_epochs=1",
        "online_expert=false",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert list((out / "wandb").glob("offline-run-*"))


def test_train_errors_are_clear(tmp_path):
    missing = run(
        "tokf-train",
        "experiment=smoke",
        f"data_dir={tmp_path / 'none'}",
        f"out_dir={tmp_path / 'run'}",
        "logger=csv",
    )
    assert missing.returncode == 2 and "no dataset at" in missing.stderr
    no_ckpt = run(
        "tokf-train",
        "experiment=smoke",
        f"out_dir={tmp_path / 'fresh'}",
        "logger=csv",
        "resume=true",
    )
    assert no_ckpt.returncode == 2 and "cannot resume" in no_ckpt.stderr
    typo = run("tokf-train", "experiment=smoke", "model.hopz=2")
    assert typo.returncode != 0 and "hopz" in typo.stderr
    assert torch.__version__.startswith("2.13")
    assert (REPO / "conf" / "train.yaml").exists()


def test_resume_auto_continues_only_where_a_last_checkpoint_exists(tmp_path):
    from tokf.training.fit import resume_path

    assert resume_path(tmp_path, "auto") is None
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "last.ckpt").write_bytes(b"")
    assert resume_path(tmp_path, "auto") == str(tmp_path / "checkpoints" / "last.ckpt")
    assert resume_path(tmp_path, False) is None


def test_ctg_recipe_trains_a_cost_to_go_policy_deployed_with_sampled_pibt(smoke_data_dir, tmp_path):
    out = tmp_path / "run"
    result = run("tokf-train", "experiment=smoke", "recipe=ctg", "model=tokf_sage",
                 "model.hops=2", "logger=csv", f"data_dir={smoke_data_dir}", f"out_dir={out}")
    assert result.returncode == 0, result.stderr[-3000:]
    assert "cases added" in result.stderr  # DAgger labelled visited states
    payload = read_policy_payload(out / "policy.pt")
    assert payload["world"]["cost_to_go"] and payload["build"]["cost_to_go"]
    assert payload["execution"]["shield"] == "pibt"
    policy = load_policy(out / "policy.pt")
    assert policy.cost_to_go and policy.model.encoder.in_channels == 4
    assert policy.execution.action_selection == "sample" and policy.execution.shield == "pibt"
    evaluation = tmp_path / "eval"
    result = run("tokf-evaluate", f"policy={out / 'policy.pt'}", f"out_dir={evaluation}",
                 f"instances={smoke_data_dir / 'test'}", "progress=false")
    assert result.returncode == 0, result.stderr[-3000:]
    assert json.loads((evaluation / "summary.json").read_text())["execution"]["shield"] == "pibt"


def test_ddp_on_cpu_trains_what_one_process_trains(smoke_data_dir, tmp_path):
    # Lightning DDP, 2 processes over gloo: the same model as one process (names, shapes),
    # loadable by tokf.load_policy, and one process writes the run's files.
    runs = {}
    for trainer in ("cpu", "ddp_cpu"):
        out = tmp_path / trainer
        result = run("tokf-train", "experiment=smoke", f"trainer={trainer}", "model=tokf_sage",
                     "model.hops=2", "logger=csv", f"data_dir={smoke_data_dir}", f"out_dir={out}")
        assert result.returncode == 0, result.stderr[-3000:]
        runs[trainer] = read_policy_payload(out / "policy.pt")
    assert result.stderr.count("policy -> ") == 1  # rank 0 only
    single, ddp = runs["cpu"]["state_dict"], runs["ddp_cpu"]["state_dict"]
    assert {k: v.shape for k, v in single.items()} == {k: v.shape for k, v in ddp.items()}
    assert runs["cpu"]["build"] == runs["ddp_cpu"]["build"]
    policy = load_policy(tmp_path / "ddp_cpu" / "policy.pt")
    policy.reset(np.zeros((5, 5), dtype=bool), np.array([[0, 0], [4, 4]]))
    actions = policy.act(np.array([[2, 2], [3, 3]]))
    assert actions.shape == (2,) and set(actions.tolist()) <= set(range(5))


def test_submitit_launcher_composes_a_slurm_training_sweep():
    result = run("tokf-train", "--config-dir", str(REPO / "sweeps"), "--config-name", "zoo",
                 "hydra/launcher=submitit_slurm", "hydra.launcher.partition=gpu",
                 "trainer=gpu", "--cfg", "hydra")
    assert result.returncode == 0, result.stderr[-2000:]
    assert "SlurmLauncher" in result.stdout and "partition: gpu" in result.stdout


def test_mixed_team_sizes_train_in_batches_of_one_size(tmp_path):
    from tokf.data.dataset import load_split
    from tokf.data.steps import MixedStepStore, TeamSizeBatchSampler

    data = tmp_path / "mixed"
    result = run("tokf-generate", "data=smoke", "data.name=mixed", f"out_dir={data}",
                 "+data.splits.train_6={num_maps: 1, num_agents: 6}",
                 "+data.splits.valid_6={num_maps: 1, num_agents: 6}",
                 "num_workers=1", "progress=false")
    assert result.returncode == 0, result.stderr[-2000:]
    sets = [load_split(data, "train"), load_split(data, "train_6")]
    assert {s.num_agents for s in sets} == {10, 6}
    store = MixedStepStore.from_cases(sets)
    sampler = TeamSizeBatchSampler(store.sizes(), 8, torch.Generator().manual_seed(0))
    seen = []
    for batch_steps in sampler:
        batch = store[batch_steps]
        sizes = set(torch.bincount(batch.batch).tolist())
        assert len(sizes) == 1 and sizes <= {6, 10}  # one team size per batch
        seen += batch_steps
    assert sorted(seen) == list(range(len(store))) and len(list(sampler)) == len(sampler)
    with pytest.raises(IndexError, match="one team size"):
        store[[0, len(store) - 1]]

    # a split of another dataset beside this one (mazes next to random maps)
    result = run("tokf-generate", "data=smoke", "data.name=mazes", "+data.map_kind=maze",
                 f"out_dir={tmp_path / 'mazes'}", "num_workers=1", "progress=false")
    assert result.returncode == 0, result.stderr[-2000:]
    out = tmp_path / "run"
    result = run("tokf-train", "experiment=smoke", "model=tokf_sage", "model.hops=2",
                 "logger=csv", f"data_dir={data}", f"out_dir={out}",
                 "datamodule.train_splits=[train,train_6,mazes/train]",
                 "datamodule.valid_splits=[valid,valid_6]")
    assert result.returncode == 0, result.stderr[-3000:]
    assert "splits train,train_6,mazes/train / valid,valid_6" in result.stderr
    policy = load_policy(out / "policy.pt")
    policy.reset(np.zeros((5, 5), dtype=bool), np.array([[0, 0], [4, 4]]))
    assert policy.act(np.array([[2, 2], [3, 3]])).shape == (2,)


def test_lifelong_recipe_learns_from_windowed_labels_and_picks_by_throughput(
    smoke_data_dir, tmp_path
):
    out = tmp_path / "run"
    result = run("tokf-train", "experiment=smoke", "recipe=lifelong", "model=tokf_sage",
                 "model.hops=2", "logger=csv", f"data_dir={smoke_data_dir}", f"out_dir={out}",
                 "callbacks.lifelong_expert.num_cases=3", "callbacks.lifelong_expert.steps=12",
                 "callbacks.rollout_validation.lifelong_steps=16")
    assert result.returncode == 0, result.stderr[-3000:]
    assert "lifelong expert: 3 rollouts" in result.stderr and "windows added" in result.stderr
    assert "cases added" not in result.stderr  # no one-shot online expert
    payload = read_policy_payload(out / "policy.pt")
    execution = payload["execution"]
    assert execution["shield"] == "pibt" and execution["action_selection"] == "argmax"
    metrics = (out / "csv" / "metrics.csv").read_text()
    assert "val/throughput" in metrics and "lifelong_expert/added_cases" in metrics
    assert json.loads((out / "run.json").read_text())["best_val_success_rate"] is None



@pytest.fixture(scope="module")
def crowd_data_dir(tmp_path_factory):
    data = tmp_path_factory.mktemp("train") / "crowd"  # 24 robots on 10x10: states in conflict
    result = run("tokf-generate", "data=smoke", "data.height=10", "data.width=10",
                 "data.num_agents=24", "data.solver.name=lacam", f"out_dir={data}",
                 "num_workers=1", "progress=false")
    assert result.returncode == 0, result.stderr[-2000:]
    return data


def test_dense_recipe_labels_crowd_states_with_windows_under_the_one_shot_execution(
    crowd_data_dir, tmp_path
):
    data = crowd_data_dir
    out = tmp_path / "run"
    # node_limit=0: CBS gives up on every state with a conflict, as it does in crowds
    result = run("tokf-train", "experiment=smoke", "recipe=dense", "model=tokf_sage",
                 "model.hops=2", "logger=csv", f"data_dir={data}", f"out_dir={out}",
                 "datamodule.train_splits=[train]", "datamodule.valid_splits=[valid]",
                 "callbacks.online_expert.num_cases=6", "callbacks.online_expert.node_limit=0",
                 "callbacks.online_expert.states_per_rollout=20")
    assert result.returncode == 0, result.stderr[-3000:]
    # CBS still labels the states without a conflict; the others are RHCR's windows
    rounds = re.findall(r"(\d+) cases added \((\d+) windowed", result.stderr)
    assert len(rounds) == 2 and sum(int(windowed) for _, windowed in rounds) > 0
    assert all(int(added) >= int(windowed) for added, windowed in rounds)
    execution = read_policy_payload(out / "policy.pt")["execution"]
    assert execution["action_selection"] == "argmax" and execution["stuck_until_goal"]
    assert execution["make_way"] and execution["give_way"]


def test_maze_repair_recipe_trains_under_the_repair_execution_it_is_deployed_with(
    crowd_data_dir, tmp_path
):
    data = crowd_data_dir
    out = tmp_path / "run"
    result = run("tokf-train", "experiment=smoke", "recipe=maze_repair", "model=tokf_sage",
                 "model.hops=2", "logger=csv", f"data_dir={data}", f"out_dir={out}",
                 "datamodule.train_splits=[train]", "datamodule.valid_splits=[valid]",
                 "callbacks.online_expert.num_cases=6", "callbacks.online_expert.node_limit=0")
    assert result.returncode == 0, result.stderr[-3000:]
    rounds = re.findall(r"(\d+) cases added \((\d+) windowed", result.stderr)
    assert len(rounds) == 2 and sum(int(windowed) for _, windowed in rounds) > 0
    execution = read_policy_payload(out / "policy.pt")["execution"]
    assert execution["repair_after"] == 32 and execution["distance_weight"] == 1.0
    assert execution["make_way"] and execution["stuck_until_goal"]
