"""init_from: a run's weights start from another policy, when the architectures match."""

from __future__ import annotations

import pytest
import torch

from tokf.rollout.policy import policy_path, read_policy_payload, save_policy_file
from tokf.training.fit import warm_start
from tokf.training.module import ImitationModule

SMALL = {"graph": "tokf_sage", "hops": 2, "cnn_channels": [3, 8, 8, 8, 8, 16],
         "knowledge_dim": 16, "hidden_dim": 16}


def _policy_file(module: ImitationModule, path):
    payload = module.policy_payload()
    save_policy_file(path, payload["build"], payload["state_dict"], payload["world"])
    return path


def test_weights_start_from_the_policy_and_only_when_it_matches(tmp_path):
    source = ImitationModule(model={**SMALL, "seed": 1})
    target = ImitationModule(model={**SMALL, "seed": 2, "num_samples": 3})  # not architecture
    before = {k: v.clone() for k, v in target.policy.state_dict().items()}
    warm_start(target, _policy_file(source, tmp_path / "source.pt"))
    after = target.policy.state_dict()
    assert any(not torch.equal(before[k], after[k]) for k in before)
    for key, value in source.policy.state_dict().items():
        assert torch.equal(value, after[key]), key

    deeper = ImitationModule(model={**SMALL, "hops": 3})
    with pytest.raises(ValueError, match=r"init_from=.*hops: 2 in source.pt, 3 here"):
        warm_start(deeper, tmp_path / "source.pt")
    with pytest.raises(ValueError, match="obs_radius"):
        warm_start(ImitationModule(model={**SMALL, "fov": 9}, obs_radius=4),
                   tmp_path / "source.pt")
    with pytest.raises(FileNotFoundError, match="no shipped policy named 'no_such_model'"):
        warm_start(target, "no_such_model")


def test_the_intent_round_starts_afresh_from_a_policy_without_it(tmp_path):
    from torch_geometric.data import Data

    source = ImitationModule(model={**SMALL, "seed": 1})
    target = ImitationModule(model={**SMALL, "seed": 2, "intent_round": True})
    warm_start(target, _policy_file(source, tmp_path / "source.pt"))
    for key, value in source.policy.state_dict().items():
        assert torch.equal(value, target.policy.state_dict()[key]), key
    generator = torch.Generator().manual_seed(0)
    data = Data(
        x=torch.randint(0, 2, (6, 3, 11, 11), generator=generator, dtype=torch.uint8),
        edge_index=torch.tensor([[0, 1, 2, 3], [1, 0, 3, 2]]),
        towards=torch.tensor([True, False, True, True]),
        displacement=torch.tensor([[1, 0], [-1, 0], [0, 2], [0, -2]]),
    )
    torch.testing.assert_close(target.policy.eval()(data), source.policy.eval()(data))
    # The other way round the round's weights would be dropped: refused.
    with pytest.raises(ValueError, match="intent_round: true in with_round.pt, false here"):
        warm_start(source, _policy_file(target, tmp_path / "with_round.pt"))
    wider = ImitationModule(model={**SMALL, "intent_round": True, "intent_dim": 8})
    with pytest.raises(ValueError, match="intent_dim: 64 in with_round.pt, 8 here"):
        warm_start(wider, tmp_path / "with_round.pt")


def test_a_shipped_model_starts_a_run_by_name():
    payload = read_policy_payload(policy_path("cnn_only_ctg"))
    module = ImitationModule(model=dict(payload["build"]))
    warm_start(module, "cnn_only_ctg")
    for key, value in payload["state_dict"].items():
        assert torch.equal(value, module.policy.state_dict()[key]), key
