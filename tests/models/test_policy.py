"""The composed policies: shapes, batching, permutation equivariance, the builder."""

from __future__ import annotations

import inspect
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from torch_geometric.data import Batch, Data

from tokf.models import Policy, build_policy

KINDS = [("none", 1)] + [
    (kind, k) for kind in ("gso", "sage", "tokf_sage", "gat") for k in (1, 2, 3)
]
FOV = 11


def case(num_agents: int, num_edges: int | None = None, seed: int = 0) -> Data:
    """Random observations and a random symmetric graph (no self loops) of ``num_agents``."""
    g = torch.Generator().manual_seed(seed)
    x = torch.randint(0, 2, (num_agents, 3, FOV, FOV), generator=g, dtype=torch.uint8)
    if num_agents < 2 or num_edges == 0:
        edge_index = torch.zeros(2, 0, dtype=torch.long)
    else:
        dense = torch.rand(num_agents, num_agents, generator=g) < 0.3
        dense = (dense | dense.T) & ~torch.eye(num_agents, dtype=torch.bool)
        target, source = dense.nonzero().T
        edge_index = torch.stack([source, target])
    towards = torch.rand(edge_index.size(1), generator=g) < 0.5
    return Data(x=x, edge_index=edge_index, towards=towards)


@pytest.mark.parametrize(("kind", "hops"), KINDS)
@pytest.mark.parametrize("num_agents", [1, 2, 10, 100])
def test_logit_shapes(kind: str, hops: int, num_agents: int) -> None:
    policy = build_policy(kind, hops=hops)
    for mode, edges in ((True, None), (False, None), (False, 0)):
        policy.train(mode)
        logits = policy(case(num_agents, edges))
        assert logits.shape == (num_agents, 5) and torch.isfinite(logits).all()


@pytest.mark.parametrize(("kind", "hops"), KINDS)
def test_a_batch_of_graphs_is_the_graphs_one_by_one(kind: str, hops: int) -> None:
    policy = build_policy(kind, hops=hops).eval()
    cases = [case(n, seed=n) for n in (3, 1, 7, 12)]
    logits = policy(Batch.from_data_list(cases))
    assert logits.shape == (23, 5)
    torch.testing.assert_close(logits, torch.cat([policy(c) for c in cases]))


@pytest.mark.parametrize(("kind", "hops"), KINDS)
def test_permuting_the_agents_permutes_the_logits(kind: str, hops: int) -> None:
    policy = build_policy(kind, hops=hops).eval()
    data = case(10, seed=3)
    perm = torch.randperm(10, generator=torch.Generator().manual_seed(1))  # new a = old perm[a]
    relabel = perm.argsort()  # old i -> new relabel[i]
    edge_order = torch.randperm(data.num_edges, generator=torch.Generator().manual_seed(2))
    permuted = Data(
        x=data.x[perm],
        edge_index=relabel[data.edge_index][:, edge_order],
        towards=data.towards[edge_order],
    )
    torch.testing.assert_close(policy(permuted), policy(data)[perm])


def test_sampling_more_than_the_degree_is_the_full_neighbourhood() -> None:
    data = case(10, seed=4)
    full = build_policy("tokf_sage", num_samples=None).eval()
    sampled = build_policy("tokf_sage", num_samples=100, eval_sampling="sample").eval()
    sampled.load_state_dict(full.state_dict())
    torch.testing.assert_close(sampled(data), full(data))


def test_sampling_in_eval_only_when_asked() -> None:
    data = case(30, seed=5)  # degree ~ 9 > 2 samples
    policy = build_policy("sage", hops=2, num_samples=2).eval()
    torch.testing.assert_close(policy(data), policy(data))
    policy.graph.eval_sampling = "sample"
    assert not torch.allclose(policy(data), policy(data))


def test_models_without_weighting_need_no_towards() -> None:
    data = case(6)
    del data.towards
    for kind in ("none", "gso", "sage"):
        assert build_policy(kind).eval()(data).shape == (6, 5)
    with pytest.raises(ValueError, match="towards"):
        build_policy("tokf_sage").eval()(data)


def test_forward_tensors_and_float_observations() -> None:
    policy = build_policy("tokf_sage", hops=2).eval()
    data = case(8)
    logits = policy.forward_tensors(data.x.float(), data.edge_index, data.towards)
    torch.testing.assert_close(logits, policy(data))


def test_thetas_name_every_tokf_layer() -> None:
    assert build_policy("sage").thetas() == {}
    assert build_policy("gso").thetas() == {}
    thetas = build_policy("tokf_sage", hops=3, weighted_layers="all", theta_towards=0.6).thetas()
    assert thetas.keys() == {
        f"layer{i}/theta_{s}" for i in range(3) for s in ("towards", "backwards")
    }
    assert thetas["layer2/theta_towards"] == pytest.approx(0.6)
    assert thetas["layer2/theta_backwards"] == pytest.approx(0.5)


def test_builder_sizes_and_head() -> None:
    policy = build_policy("sage", hops=2, graph_out_dim=128, head_hidden=[64, 32])
    assert isinstance(policy, Policy) and policy.graph.out_dim == 128
    linears = [m for m in policy.head.modules() if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(128, 64), (64, 32), (32, 5)]
    assert build_policy("none").head.in_features == 128
    assert build_policy("gso", hops=3).graph.layers[0].taps == 3
    with pytest.raises(ValueError, match="graph kind"):
        build_policy("gcn")


def test_builder_keywords_are_the_hydra_config_names() -> None:
    import yaml

    config = Path(__file__).resolve().parents[2] / "conf" / "model" / "tokf_sage.yaml"
    keys = set(yaml.safe_load(config.read_text()))
    assert keys == set(inspect.signature(build_policy).parameters)


def test_models_import_without_lightning_hydra_or_wandb() -> None:
    code = (
        "import sys, tokf.models\n"
        "banned = {'lightning', 'pytorch_lightning', 'hydra', 'wandb'}\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in banned))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"
