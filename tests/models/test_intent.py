"""The intent round (tokf.models.intent): neighbours' tentative moves as a second round."""

from __future__ import annotations

import pytest
import torch
from torch_geometric.data import Data

from tokf.models import build_policy
from tokf.models.onboard import OnboardPolicy

FOV = 11


def case(num_agents: int = 8, seed: int = 0) -> Data:
    """Random views, a random symmetric graph and displacements that agree with positions."""
    g = torch.Generator().manual_seed(seed)
    x = torch.randint(0, 2, (num_agents, 3, FOV, FOV), generator=g, dtype=torch.uint8)
    positions = torch.randint(0, 6, (num_agents, 2), generator=g)
    dense = torch.rand(num_agents, num_agents, generator=g) < 0.4
    dense = (dense | dense.T) & ~torch.eye(num_agents, dtype=torch.bool)
    target, source = dense.nonzero().T
    edge_index = torch.stack([source, target])
    towards = torch.rand(edge_index.size(1), generator=g) < 0.5
    displacement = positions[source] - positions[target]
    return Data(x=x, edge_index=edge_index, towards=towards, displacement=displacement)


def trained_intent(policy) -> None:
    """Move the round's zero-initialised output layer off zero, as training does."""
    with torch.no_grad():
        torch.nn.init.normal_(policy.intent.update_mlp[-1].weight, std=0.5)


@pytest.mark.parametrize("kind", ["none", "tokf_sage"])
def test_the_round_starts_as_the_first_round_and_then_listens(kind: str) -> None:
    policy = build_policy(kind, intent_round=True).eval()
    data = case()
    first, second = policy.round_logits(data)
    torch.testing.assert_close(second, first)  # zero-initialised: the first round alone
    trained_intent(policy)
    first, second = policy.round_logits(data)
    assert not torch.allclose(second, first)
    # What the neighbours intend and where they stand is what the round reads.
    moved = Data(**{**data.to_dict(), "displacement": data.displacement.flip(-1)})
    assert not torch.allclose(policy(moved), second)
    alone = Data(**{**data.to_dict(), "edge_index": data.edge_index[:, :0]})
    alone.towards, alone.displacement = data.towards[:0], data.displacement[:0]
    if kind == "none":  # CNN-only + intents: the neighbours speak in the second round only
        torch.testing.assert_close(policy.round_logits(alone)[0], first)


def test_permuting_the_agents_permutes_the_logits() -> None:
    policy = build_policy("tokf_sage", intent_round=True).eval()
    trained_intent(policy)
    data = case(10, seed=3)
    perm = torch.randperm(10, generator=torch.Generator().manual_seed(1))
    relabel = perm.argsort()
    order = torch.randperm(data.num_edges, generator=torch.Generator().manual_seed(2))
    permuted = Data(
        x=data.x[perm],
        edge_index=relabel[data.edge_index][:, order],
        towards=data.towards[order],
        displacement=data.displacement[order],
    )
    torch.testing.assert_close(policy(permuted), policy(data)[perm])


def test_a_policy_without_the_round_has_one_round_and_ignores_displacement() -> None:
    policy = build_policy("tokf_sage").eval()
    data = case()
    assert policy.intent is None and len(policy.round_logits(data)) == 1
    plain = Data(x=data.x, edge_index=data.edge_index, towards=data.towards)
    torch.testing.assert_close(policy(plain), policy(data))


def test_the_round_needs_displacements_and_has_no_onboard_form() -> None:
    policy = build_policy("tokf_sage", intent_round=True).eval()
    data = case()
    with pytest.raises(ValueError, match="displacement"):
        policy(Data(x=data.x, edge_index=data.edge_index, towards=data.towards))
    with pytest.raises(ValueError, match="intent round"):
        OnboardPolicy(policy)


def test_training_fits_both_rounds() -> None:
    from tokf.training.module import ImitationModule

    module = ImitationModule(model={"graph": "tokf_sage", "hops": 1, "intent_round": True})
    batch = case()
    batch.y = torch.randint(0, 5, (batch.num_nodes,))
    batch.num_graphs = 1
    module.log = lambda *args, **kwargs: None
    loss = module._step(batch, "train")
    loss.backward()
    assert module.policy.intent.update_mlp[-1].weight.grad.abs().sum() > 0
    assert module.policy.encoder.linear.weight.grad.abs().sum() > 0
