"""tokf-export: one robot's decision, equal to the batched policy, runnable without tokf."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import torch
from support import run

from tokf.deploy import _runner, _write, record_steps
from tokf.models import build_policy
from tokf.models.onboard import OnboardPolicy, OnnxDecision
from tokf.rollout.policy import LearnedPolicy, load_policy

# A robot's decision outside tokf: tokf is made unimportable before the file is loaded.
_RUN_WITHOUT_TOKF = """
import sys, json
sys.modules["tokf"] = None
import numpy as np
path, fmt, inputs = sys.argv[1], sys.argv[2], np.load(sys.argv[3])
observation, towards = inputs["observation"], inputs["towards"]
incoming = [inputs[f"incoming_{k}"] for k in range(int(inputs["rounds"]))]
if fmt == "torchscript":
    import torch
    module = torch.jit.load(path)
    logits = module(torch.from_numpy(observation), [torch.from_numpy(m) for m in incoming],
                    torch.from_numpy(towards)).numpy()
else:
    import onnxruntime
    session = onnxruntime.InferenceSession(path)
    names = [i.name for i in session.get_inputs()]
    values = {"observation": observation, "towards": towards}
    values.update({f"incoming_{k}": m for k, m in enumerate(incoming)})
    logits = session.run(None, {name: values[name] for name in names})[0]
print(json.dumps(logits.tolist()))
"""


def policy_named(name: str) -> LearnedPolicy:
    """A shipped model, or ``gat``: an untrained GATv2 policy (two layers of two heads; no
    attention model is shipped), its weights seeded."""
    if name != "gat":
        return load_policy(name)
    torch.manual_seed(0)
    return LearnedPolicy(build_policy(graph="gat", hops=2, attention_heads=2), name="gat")


@pytest.mark.parametrize(
    "name", ["tokf_sage_k3", "sage_k2", "gso_k3", "cnn_only", "sage_k3_ctg", "gat"]
)
def test_onboard_decision_equals_the_batched_policy(name):
    policy = policy_named(name)
    onboard = torch.jit.script(OnboardPolicy(policy.model))
    steps = record_steps(policy, settings=((20, 16), (5, 24)), steps=2)
    isolated = 0
    for step in steps:
        for index in range(step.observations.shape[0]):
            observation, incoming, towards = step.robot(index)
            isolated += int(len(towards) == 0)
            with torch.inference_mode():
                logits = onboard(observation, incoming, towards)
            torch.testing.assert_close(logits, step.logits[index], atol=1e-4, rtol=1e-4)
    assert isolated > 0  # robots without neighbours are covered too
    # Step by step, as robots run it: encode, then per round send / receive / fuse, decide.
    step = steps[0]
    states = [onboard.encode(step.observations[i]) for i in range(step.observations.shape[0])]
    source, target = step.edge_index
    degree = torch.bincount(target, minlength=len(states)).tolist()
    for round in range(onboard.rounds):
        sent = [onboard.outgoing(round, s, degree[i]) for i, s in enumerate(states)]
        states = [
            onboard.fuse(
                round,
                s,
                torch.stack([sent[j] for j in source[target == i].tolist()])
                if degree[i]
                else torch.zeros(0, sent[0].shape[0]),
                step.towards[target == i],
            )
            for i, s in enumerate(states)
        ]
    decided = torch.stack([onboard.decide(s) for s in states])
    torch.testing.assert_close(decided, step.logits, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize(
    ("name", "file_format"), [("tokf_sage_k3_ctg", "torchscript"), ("tokf_sage_k3", "onnx")]
)
def test_export_command_writes_a_file_that_runs_without_tokf(tmp_path, name, file_format):
    result = run("tokf-export", f"policy={name}", f"format={file_format}", f"out_dir={tmp_path}")
    assert result.returncode == 0, result.stderr
    suffix = {"torchscript": ".pt", "onnx": ".onnx"}[file_format]
    path = tmp_path / f"{name}{suffix}"
    card = json.loads((tmp_path / f"{name}{suffix}.json").read_text())
    assert card["rounds"] == 3 and card["check"]["max_abs_diff"] <= 1e-4
    assert card["check"]["without_neighbours"] > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, path.name + ".json"])

    policy = load_policy(name)
    step = record_steps(policy, settings=((12, 12),), steps=1, seed=7)[0]
    observation, incoming, towards = step.robot(int(step.edge_index[1][0]))
    inputs = tmp_path / "inputs.npz"
    np.savez(
        inputs,
        observation=observation.numpy(),
        towards=towards.numpy(),
        rounds=len(incoming),
        **{f"incoming_{k}": m.numpy() for k, m in enumerate(incoming)},
    )
    command = [sys.executable, "-c", _RUN_WITHOUT_TOKF, str(path), file_format, str(inputs)]
    done = subprocess.run(command, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    logits = np.array(json.loads(done.stdout))
    index = int(step.edge_index[1][0])
    np.testing.assert_allclose(logits, step.logits[index].numpy(), atol=1e-4)


@pytest.mark.parametrize("file_format", ["torchscript", "onnx"])
def test_attention_exports_to_both_formats(tmp_path, file_format):
    """GATv2's per-robot form written as the files tokf-export writes, and run from them: any
    number of neighbours (the ONNX graph keeps it symbolic), none included."""
    policy = policy_named("gat")
    onboard = OnboardPolicy(policy.model).eval()
    dense, sparse = record_steps(policy, settings=((12, 10), (4, 24)), steps=1)
    path = tmp_path / f"gat{'.pt' if file_format == 'torchscript' else '.onnx'}"
    _write(onboard, file_format, path, dense.robot(int(dense.edge_index[1][0])))
    run = _runner(path, file_format, OnnxDecision(onboard))
    neighbours = set()
    for step in (dense, sparse):
        for index in range(step.observations.shape[0]):
            observation, incoming, towards = step.robot(index)
            neighbours.add(len(towards))
            logits = run(observation, incoming, towards)
            np.testing.assert_allclose(logits, step.logits[index].numpy(), atol=1e-4)
    assert 0 in neighbours and len(neighbours) > 2


def test_export_rejects_what_it_cannot_export(tmp_path):
    for overrides, message in (
        (["policy=pibt"], "not a learned policy"),
        (["policy=tokf_sage_k3", "format=tflite"], "format must be one of"),
        ([f"policy={tmp_path}/missing.ckpt"], "missing.ckpt"),
    ):
        result = run("tokf-export", *overrides, f"out_dir={tmp_path / 'out'}")
        assert result.returncode == 2 and message in result.stderr, result.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_an_unknown_graph_family_is_refused_not_exported_wrong():
    model = load_policy("cnn_only").model
    assert OnboardPolicy(model).rounds == 0
    model.graph.kind = "gatv2"  # a family added without its per-robot form
    with pytest.raises(ValueError, match="no onboard form for graph kind 'gatv2'"):
        OnboardPolicy(model)
