"""The field-of-view encoder: Li et al.'s VGG-style CNN (SPEC §3)."""

from __future__ import annotations

import copy
from collections.abc import Sequence

import torch
from torch import Tensor, nn
from torch.nn import functional
from torch.nn.utils.fusion import fuse_conv_bn_eval

LI_CHANNELS = (3, 32, 32, 64, 64, 128)
# Robots encoded at a time by the inference network: a chunk's activations stay in the CPU's
# caches (10,000 robots' first conv output is 128 MB); measured in tokf.bench.lifelong_scale.
INFERENCE_CHUNK = 1024


class LiCNN(nn.Module):
    """Li et al.'s CNN: ``3x3`` conv + BatchNorm + ReLU blocks, max-pools, then a Linear.

    Maps an ``M x C x fov x fov`` observation (uint8 or float; any extra leading dimensions
    are kept) to an ``M x out_dim`` knowledge vector. With the defaults (fov 11, channels
    3-32-32-64-64-128, pools after the 1st, 3rd and 5th conv) the spatial side goes
    11 -> 5 -> 2 -> 1, so the Linear sees 128 features.

    Args:
        fov: side of the square field of view.
        channels: input channels followed by each conv's output channels.
        pool_after: 1-based numbers of the convs followed by a ``2x2`` max-pool.
        out_dim: size of the knowledge vector.
    """

    def __init__(
        self,
        fov: int = 11,
        channels: Sequence[int] = LI_CHANNELS,
        pool_after: Sequence[int] = (1, 3, 5),
        out_dim: int = 128,
        input_offset: Sequence[float] | None = None,
        input_scale: Sequence[float] | None = None,
    ) -> None:
        super().__init__()
        channels, pool_after = tuple(channels), set(pool_after)
        if len(channels) < 2:
            raise ValueError(f"channels needs an input and at least one conv, got {channels}")
        if not pool_after <= set(range(1, len(channels))):
            raise ValueError(
                f"pool_after {sorted(pool_after)} names convs outside 1..{len(channels) - 1}"
            )
        self.fov, self.in_channels, self.out_dim = fov, channels[0], out_dim
        # How raw (uint8) channels become inputs, x -> (x - offset) * scale: identity for the
        # binary channels, [-1, 1] for the cost-to-go. Derived from the build arguments, so
        # not part of the weights (persistent=False).
        normalize = input_offset is not None or input_scale is not None
        offset = torch.tensor(input_offset or [0.0] * channels[0]).reshape(1, -1, 1, 1)
        scale = torch.tensor(input_scale or [1.0] * channels[0]).reshape(1, -1, 1, 1)
        if offset.shape[1] != channels[0] or scale.shape[1] != channels[0]:
            raise ValueError(f"input_offset / input_scale need {channels[0]} values")
        self.register_buffer("input_offset", offset, persistent=False)
        self.register_buffer("input_scale", scale, persistent=False)
        self.normalize = normalize

        layers: list[nn.Module] = []
        side = fov
        for number, (c_in, c_out) in enumerate(zip(channels[:-1], channels[1:]), start=1):
            # No conv bias: BatchNorm's shift makes it redundant.
            layers += [nn.Conv2d(c_in, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out)]
            layers.append(nn.ReLU(inplace=True))
            if number in pool_after:
                layers.append(nn.MaxPool2d(2))
                side //= 2  # MaxPool2d(2) floors odd sides
        if side < 1:
            raise ValueError(f"fov {fov} is too small for {len(pool_after)} 2x2 max-pools")
        self.features = nn.Sequential(*layers)
        self.linear = nn.Linear(channels[-1] * side * side, out_dim)
        self.channels_last = False
        self.chunk: int | None = None  # robots encoded at a time (None: all at once)

    def use_channels_last(self) -> LiCNN:
        """Run the convolutions in channels-last layout (faster on CPU with oneDNN); the
        result is the same."""
        self.features.to(memory_format=torch.channels_last)
        self.channels_last = True
        return self

    def for_inference(self) -> LiCNN:
        """A copy for deciding, not training: every BatchNorm folded into its convolution (its
        running statistics), each convolution computing only the cells its max-pool keeps
        (an odd side's last row and column are dropped by the pool: 17 % of the work at fov
        11), channels-last layout, :data:`INFERENCE_CHUNK` robots at a time; 4-5x faster on
        CPU, outputs equal to float rounding (about 1e-5)."""
        fused = copy.deepcopy(self).eval()
        kept: list[nn.Module] = []
        for layer in fused.features:
            if isinstance(layer, nn.BatchNorm2d) and kept and isinstance(kept[-1], nn.Conv2d):
                kept[-1] = fuse_conv_bn_eval(kept[-1], layer)
            else:
                kept.append(layer)
        # The side of every layer's input, then, from the Linear back, the side it needs.
        sides = [self.fov]
        for layer in kept:
            sides.append(sides[-1] // 2 if isinstance(layer, nn.MaxPool2d) else sides[-1])
        needed = sides[-1]
        for index in reversed(range(len(kept))):
            layer = kept[index]
            if isinstance(layer, nn.MaxPool2d):
                needed *= 2
            elif isinstance(layer, nn.Conv2d):
                if needed < sides[index + 1]:
                    kept[index] = CroppedConv(layer, sides[index], needed)
                needed = min(needed + 1, sides[index])  # a 3x3 conv reads one cell further
        fused.features = nn.Sequential(*kept)
        fused.chunk = INFERENCE_CHUNK
        return fused.use_channels_last()

    def forward(self, observation: Tensor) -> Tensor:
        leading = observation.shape[:-3]
        x = observation.reshape(-1, *observation.shape[-3:])
        if self.chunk is not None and len(x) > self.chunk:
            parts = [self._encode(x[i : i + self.chunk]) for i in range(0, len(x), self.chunk)]
            return torch.cat(parts).reshape(*leading, self.out_dim)
        return self._encode(x).reshape(*leading, self.out_dim)

    def _encode(self, x: Tensor) -> Tensor:
        if not x.is_floating_point():
            x = x.float()
        if self.normalize:
            x = (x - self.input_offset) * self.input_scale
        if self.channels_last:
            x = x.contiguous(memory_format=torch.channels_last)
        x = self.features(x).flatten(1)
        return self.linear(x)


class CroppedConv(nn.Module):
    """A ``3x3`` convolution with padding 1 that computes only its output's first ``out_side``
    rows and columns (what the max-pool after it reads): the same numbers on those cells."""

    def __init__(self, conv: nn.Conv2d, in_side: int, out_side: int) -> None:
        super().__init__()
        if conv.kernel_size != (3, 3) or conv.padding != (1, 1) or conv.stride != (1, 1):
            raise ValueError(f"CroppedConv takes a 3x3 conv with padding 1, got {conv}")
        self.conv = nn.Conv2d(
            conv.in_channels, conv.out_channels, 3, padding=0, bias=conv.bias is not None
        )
        self.conv.load_state_dict(conv.state_dict())
        # Output cells 0..out_side-1 read input cells -1..out_side: pad one before, and after
        # only where out_side reaches the input's last cell.
        self.after = max(out_side + 1 - in_side, 0)
        self.keep = min(out_side + 1, in_side)

    def forward(self, x: Tensor) -> Tensor:
        x = x[..., : self.keep, : self.keep]
        return self.conv(functional.pad(x, (1, self.after, 1, self.after)))
