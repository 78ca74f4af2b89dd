"""LiCNN: shapes, the flattened size from the fov, uint8 input."""

from __future__ import annotations

import pytest
import torch

from tokf.models import LiCNN


@pytest.mark.parametrize(("fov", "side"), [(9, 1), (11, 1), (16, 2), (21, 2)])
def test_flattened_size_follows_the_fov(fov: int, side: int) -> None:
    cnn = LiCNN(fov=fov)
    assert cnn.linear.in_features == 128 * side * side
    assert cnn(torch.zeros(4, 3, fov, fov)).shape == (4, 128)


def test_configurable_channels_and_pools() -> None:
    cnn = LiCNN(fov=11, channels=(3, 8, 16), pool_after=(2,), out_dim=32)
    assert cnn.linear.in_features == 16 * 5 * 5
    assert cnn(torch.zeros(2, 3, 11, 11)).shape == (2, 32)


def test_rejects_a_fov_too_small_for_the_pools() -> None:
    with pytest.raises(ValueError, match="too small"):
        LiCNN(fov=7)


def test_uint8_and_float_inputs_agree_and_leading_dims_are_kept() -> None:
    torch.manual_seed(0)
    cnn = LiCNN().eval()
    observation = torch.randint(0, 2, (2, 5, 3, 11, 11), dtype=torch.uint8)
    out = cnn(observation)
    assert out.shape == (2, 5, 128)
    torch.testing.assert_close(out, cnn(observation.float()))
    torch.testing.assert_close(out[1], cnn(observation[1]))


@pytest.mark.parametrize("fov", [9, 11, 12])
def test_the_inference_network_gives_the_trained_ones_outputs(fov: int) -> None:
    """BatchNorm folded, convolutions cropped to what their pools read, chunks of robots: the
    same knowledge vectors to float rounding, at any fov, in one chunk or several."""
    torch.manual_seed(fov)
    encoder = LiCNN(fov=fov, channels=(4, 8, 8, 16, 16, 32), out_dim=16)
    with torch.no_grad():
        for layer in encoder.features:  # running statistics of a trained network
            if isinstance(layer, torch.nn.BatchNorm2d):
                layer.running_mean.uniform_(-1, 1)
                layer.running_var.uniform_(0.5, 2)
    encoder.eval()
    fast = encoder.for_inference()
    fast.chunk = 7
    x = torch.randint(0, 3, (2, 25, 4, fov, fov), dtype=torch.uint8)
    with torch.no_grad():
        expected = encoder(x)
        assert torch.allclose(fast(x), expected, atol=1e-5)
        fast.chunk = None
        assert torch.allclose(fast(x), expected, atol=1e-5)
    cropped = sum(type(layer).__name__ == "CroppedConv" for layer in fast.features)
    assert cropped == {9: 1, 11: 2, 12: 1}[fov]  # an odd side before a pool: 9; 11, 5; 3
