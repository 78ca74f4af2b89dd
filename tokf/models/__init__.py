"""The learned models: plain torch / PyG modules (no Lightning, Hydra or W&B here)."""

from tokf.models.encoder import LiCNN
from tokf.models.graph import GraphStack, GSOConv, TOKFSAGEConv, sample_neighbours
from tokf.models.policy import NUM_ACTIONS, Policy, build_policy

__all__ = [
    "NUM_ACTIONS",
    "GSOConv",
    "GraphStack",
    "LiCNN",
    "Policy",
    "TOKFSAGEConv",
    "build_policy",
    "sample_neighbours",
]
