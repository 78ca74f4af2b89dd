"""The graph layers of the policy family (SPEC §3): GraphSAGE / TOKF-GraphSAGE and GSO, and
attention over neighbours (GATv2, issue 19).

Graphs come in PyG's layout: ``edge_index`` is ``2 x E``, row 0 the source j (the neighbour
sending its message), row 1 the target i (the agent receiving it), without self loops, as
:func:`tokf.world.observe.communication_graph` builds them. ``towards`` (E bool) says whether
source j lies in target i's towards half-plane. A batch of cases is one block-diagonal graph
(a PyG ``Batch``); every layer here only looks at ``edge_index``, so that just works.
"""

from __future__ import annotations

import warnings
from typing import Literal

import torch
from torch import Tensor, nn
from torch.nn import functional
from torch_geometric.nn import GATv2Conv, MessagePassing
from torch_geometric.nn.conv.gcn_conv import gcn_norm

GraphKind = Literal["none", "gso", "sage", "tokf_sage", "gat"]
GRAPH_KINDS = ("none", "gso", "sage", "tokf_sage", "gat")
THETA_MIN = 1e-3
# From this many edges (thousands of robots in one graph) a SAGE layer that decides (no
# gradient) aggregates with one sparse product instead of gathering a message per edge: ~3x
# faster there, equal to float rounding; below it (every rollout of up to ~1,000 robots) and
# in training, the per-edge messages as always.
SPARSE_MIN_EDGES = 100_000


def sample_neighbours(
    edge_index: Tensor,
    num_nodes: int,
    num_samples: int | None,
    generator: torch.Generator | None = None,
) -> Tensor:
    """An E-bool mask keeping up to ``num_samples`` incoming edges of every target node.

    Each target keeps a uniformly random subset of its incoming edges, without replacement
    (all of them when it has at most ``num_samples``). Vectorised: every edge draws a random
    key, edges are sorted by (target, key), and an edge is kept when its rank inside its
    target's group is below ``num_samples``; a random order's first k is a uniform k-subset.
    ``num_samples=None`` keeps every edge. The keys come from ``generator`` when given (it
    must live on ``edge_index``'s device), so a seeded generator gives reproducible samples.
    """
    num_edges = edge_index.size(1)
    device = edge_index.device
    if num_samples is None:
        return torch.ones(num_edges, dtype=torch.bool, device=device)
    target = edge_index[1]
    keys = torch.rand(num_edges, generator=generator, device=device)
    # Sort by key, then stably by target: within a target the edges stay in key order.
    order = keys.argsort()
    order = order[target[order].argsort(stable=True)]
    counts = torch.bincount(target, minlength=num_nodes)
    group_start = counts.cumsum(0) - counts
    rank = torch.arange(num_edges, device=device) - group_start[target[order]]
    keep = torch.empty(num_edges, dtype=torch.bool, device=device)
    keep[order] = rank < num_samples
    return keep


def sage_output(out: Tensor, activation: bool, normalize: bool) -> Tensor:
    """A SAGE layer's last touch: σ = ReLU, then L2-normalised rows (each optional). Shared
    with the per-robot layer of :mod:`tokf.models.onboard`, which TorchScript compiles."""
    if activation:
        out = out.relu()
    if normalize:
        out = functional.normalize(out, p=2.0, dim=-1)
    return out


class TOKFSAGEConv(MessagePassing):
    r"""GraphSAGE mean aggregation over the node and its neighbours, with TOKF's weighting.

    .. math::
        h_i = \sigma\big(W \cdot \mathrm{mean}(\{x_i\} \cup \{s_{ij} x_j : j \in N(i)\})\big),
        \qquad x_i' = h_i / \lVert h_i \rVert_2

    With ``weighted=False``, :math:`s_{ij} = 1`: plain GraphSAGE (Hamilton et al.'s mean
    aggregator, SPEC §3). With ``weighted=True`` (TOKF-GraphSAGE), neighbour j's message is
    scaled by

    .. math::
        s_{ij} = \frac{2\theta_t}{\theta_t + \theta_b} \text{ if j is towards i, else }
                 \frac{2\theta_b}{\theta_t + \theta_b},

    with :math:`\theta_t, \theta_b` learned scalars. The paper writes the fractions
    :math:`\theta/(\theta_t+\theta_b)` alone; those sum to 1, so at the paper's init
    :math:`\theta_t = \theta_b` every neighbour's message would be halved and TOKF would start
    as a *different* model from GraphSAGE (neighbours down-weighted against the node itself).
    The constant 2 makes the two factors sum to 2 instead: :math:`\theta_t = \theta_b` gives
    :math:`s_{ij} = 1` and the layer is then exactly GraphSAGE, so TOKF only adds the learned
    towards/backwards redistribution and nothing else. Only the ratio
    :math:`\theta_t/\theta_b` matters (the factors are scale invariant). The node's own term
    is never scaled.

    Because W is linear, :math:`W \cdot \mathrm{mean}(\cdot) = \mathrm{mean}(W \cdot)`: the
    features are projected before aggregating (cheaper when the layer shrinks them, 128 -> 7)
    and the bias is added after.

    Args:
        in_channels: input feature size.
        out_channels: output feature size.
        weighted: apply TOKF's towards/backwards weighting (needs ``towards`` in forward).
        theta_towards: initial :math:`\theta_t`.
        theta_backwards: initial :math:`\theta_b`.
        activation: apply σ = ReLU (may be turned off for a last layer).
        normalize: L2-normalise the output rows.
        bias: learn a bias in W.
        root_weight: GraphSAGE's self/neighbour split, ``σ(W_r x_i + W · mean_j s_ij x_j)``
            (Hamilton et al.'s Algorithm 1, ``W · [x_i ‖ mean]``, as PyG's and DGL's SAGEConv
            compute it), instead of one W over ``mean({x_i} ∪ {s_ij x_j})``. The mean over
            self and neighbours dilutes an agent's own knowledge (its goal direction) with
            each layer: measured on data=cpu, 3 such layers learn the expert's actions far
            more slowly than the CNN alone; the split keeps the agent's own view intact.
    """

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        weighted: bool = True,
        theta_towards: float = 0.5,
        theta_backwards: float = 0.5,
        activation: bool = True,
        normalize: bool = True,
        bias: bool = True,
        root_weight: bool = False,
    ) -> None:
        super().__init__(aggr="mean")
        self.in_channels, self.out_channels = in_channels, out_channels
        self.root_weight = root_weight
        self.lin_root = nn.Linear(in_channels, out_channels, bias=False) if root_weight else None
        self.weighted, self.activation, self.normalize = weighted, activation, normalize
        self.theta_init = (float(theta_towards), float(theta_backwards))
        self.lin = nn.Linear(in_channels, out_channels, bias=False)
        self.bias = nn.Parameter(torch.empty(out_channels)) if bias else None
        # Unweighted layers own no θ at all: unused parameters would trouble DDP and logging.
        if weighted:
            self.theta_towards = nn.Parameter(torch.tensor(self.theta_init[0]))
            self.theta_backwards = nn.Parameter(torch.tensor(self.theta_init[1]))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        super().reset_parameters()
        self.lin.reset_parameters()
        if self.lin_root is not None:
            self.lin_root.reset_parameters()
        if self.bias is not None:
            nn.init.zeros_(self.bias)
        if self.weighted:
            with torch.no_grad():
                self.theta_towards.fill_(self.theta_init[0])
                self.theta_backwards.fill_(self.theta_init[1])

    def edge_scale(self, towards: Tensor) -> Tensor:
        """The per-edge factor :math:`s_{ij}` for a ``towards`` mask (E bool)."""
        # θ stay positive (clamped at THETA_MIN): the factors need θ_t + θ_b > 0, and a
        # negative θ would flip the sign of messages instead of weighting them.
        theta_t = self.theta_towards.clamp(min=THETA_MIN)
        theta_b = self.theta_backwards.clamp(min=THETA_MIN)
        return torch.where(towards, 2 * theta_t, 2 * theta_b) / (theta_t + theta_b)

    def forward(
        self,
        x: Tensor,
        edge_index: Tensor,
        towards: Tensor | None = None,
        edge_mask: Tensor | None = None,
    ) -> Tensor:
        if self.weighted and towards is None:
            raise ValueError("a weighted TOKFSAGEConv needs the edges' `towards` mask")
        if edge_mask is not None:
            edge_index = edge_index[:, edge_mask]
            towards = towards[edge_mask] if towards is not None else None
        if towards is not None:
            towards = towards.bool()
        num_nodes = x.size(0)
        scale = self.edge_scale(towards) if self.weighted else None
        if self.root_weight:
            # Hamilton et al.'s Algorithm 1 (and PyG's / DGL's SAGEConv): the node's own
            # features get their own weights, its neighbours' mean another.
            root = self.lin_root(x)
            x = self.lin(x)
            scale = None if scale is None else scale.to(x.dtype)
            out = root + self._aggregate(edge_index, x, scale)
        else:
            x = self.lin(x)
            # The node's own term joins the mean as a self loop with factor 1.
            loops = torch.arange(num_nodes, device=x.device).expand(2, -1)
            edge_index = torch.cat([edge_index, loops], dim=1)
            if scale is not None:
                scale = torch.cat([scale, x.new_ones(num_nodes)]).to(x.dtype)
            out = self._aggregate(edge_index, x, scale)
        if self.bias is not None:
            out = out + self.bias
        return sage_output(out, self.activation, self.normalize)

    def _aggregate(self, edge_index: Tensor, x: Tensor, scale: Tensor | None) -> Tensor:
        """The mean of ``scale``-weighted messages ``x_j`` at every target node."""
        num_nodes = x.size(0)
        if edge_index.size(1) < SPARSE_MIN_EDGES or torch.is_grad_enabled():
            return self.propagate(edge_index, x=x, scale=scale, size=(num_nodes, num_nodes))
        values = x.new_ones(edge_index.size(1)) if scale is None else scale
        # Row = target, column = source: (A x)_i sums i's incoming messages; mean: / count.
        order = torch.argsort(edge_index[1], stable=True)
        source, target, values = edge_index[0][order], edge_index[1][order], values[order]
        count = torch.bincount(target, minlength=num_nodes)
        rows = torch.zeros(num_nodes + 1, dtype=torch.int64, device=x.device)
        rows[1:] = torch.cumsum(count, 0)
        with warnings.catch_warnings():  # "sparse CSR support is in beta": we use its product
            warnings.simplefilter("ignore", UserWarning)
            adjacency = torch.sparse_csr_tensor(rows, source, values, (num_nodes, num_nodes))
            total = adjacency @ x
        return total / count.clamp(min=1).to(x.dtype).unsqueeze(-1)

    def message(self, x_j: Tensor, scale: Tensor | None) -> Tensor:
        return x_j if scale is None else scale.unsqueeze(-1) * x_j

    def __repr__(self) -> str:
        return (
            f"{self.__class__.__name__}({self.in_channels}, {self.out_channels}, "
            f"weighted={self.weighted})"
        )


class GSOConv(nn.Module):
    r"""Li et al.'s graph filter :math:`\sum_{k=0}^{K-1} S^k X A_k` (+ bias, optional ReLU).

    S is the degree-normalised adjacency :math:`D^{-1/2} A D^{-1/2}` without self loops,
    built from ``edge_index`` alone; an isolated node has a zero row (its degree's inverse
    square root is set to 0, not inf), so it only sees its own tap :math:`X A_0`. ``K=1`` is
    no communication at all. The taps are stacked into one Linear over
    :math:`[X, SX, \dots, S^{K-1}X]`, so :math:`A_k` is the k-th column block of its weight.

    Args:
        in_channels: input feature size.
        out_channels: output feature size.
        taps: the number of filter taps K (>= 1).
        bias: learn a bias.
        activation: apply ReLU to the output.
    """

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        taps: int = 3,
        bias: bool = True,
        activation: bool = True,
    ) -> None:
        super().__init__()
        if taps < 1:
            raise ValueError(f"GSOConv needs at least one tap, got {taps}")
        self.in_channels, self.out_channels, self.taps = in_channels, out_channels, taps
        self.activation = activation
        self.lin = nn.Linear(taps * in_channels, out_channels, bias=bias)

    def reset_parameters(self) -> None:
        self.lin.reset_parameters()

    def tap(self, k: int) -> Tensor:
        """The ``in x out`` filter matrix :math:`A_k`."""
        return self.lin.weight[:, k * self.in_channels : (k + 1) * self.in_channels].T

    def forward(self, x: Tensor, edge_index: Tensor) -> Tensor:
        shifted = [x]
        if self.taps > 1:
            num_nodes = x.size(0)
            _, weight = gcn_norm(edge_index, None, num_nodes, add_self_loops=False)
            source, target = edge_index
            weight = weight.to(x.dtype).unsqueeze(-1)
            for _ in range(self.taps - 1):  # K-1 sparse products S (S^k X)
                shifted.append(
                    x.new_zeros(x.shape).index_add_(0, target, weight * shifted[-1][source])
                )
        out = self.lin(torch.cat(shifted, dim=-1))
        return out.relu() if self.activation else out

    def __repr__(self) -> str:
        return f"{self.__class__.__name__}({self.in_channels}, {self.out_channels}, K={self.taps})"


class GraphStack(nn.Module):
    """The graph part of a policy, chosen by ``kind`` (SPEC §3).

    - ``none``: identity (CNN-only); ``out_dim == in_dim``.
    - ``gso``: one :class:`GSOConv` with ``hops`` taps, ``in_dim -> out_dim``.
    - ``sage`` / ``tokf_sage``: ``hops`` :class:`TOKFSAGEConv` layers
      ``in_dim -> hidden_dim -> ... -> out_dim``; each layer draws its own sample of up to
      ``num_samples`` neighbours per node in training mode, and in eval mode too when
      ``eval_sampling="sample"`` (``"full"``: every neighbour). For ``tokf_sage``,
      ``weighted_layers`` says which layers apply the towards/backwards weighting:
      ``"first"``, ``"all"`` or ``"last"``; ``sage`` never weights.
    - ``gat``: ``hops`` GATv2 layers (PyG's :class:`~torch_geometric.nn.GATv2Conv`, the same
      dimensions), each with ``attention_heads`` heads averaged: a robot weights each
      neighbour's message (and its own, a self loop) by attention over both ends' knowledge
      and whether the neighbour lies towards its goal (``towards`` as the edge feature: the
      TOKF half-plane, learned rather than two constants, as MAGAT attends over neighbours).
      Every neighbour attends; nothing is sampled.

    Sampling draws from a generator seeded with ``seed``, created lazily on the graph's device
    (it is not part of the state dict).
    """

    def __init__(
        self,
        kind: GraphKind = "tokf_sage",
        in_dim: int = 128,
        hidden_dim: int = 128,
        out_dim: int = 7,
        hops: int = 3,
        num_samples: int | None = 5,
        eval_sampling: Literal["full", "sample"] = "full",
        weighted_layers: Literal["first", "all", "last"] = "first",
        theta_towards: float = 0.5,
        theta_backwards: float = 0.5,
        activate_last: bool = True,
        root_weight: bool = False,
        attention_heads: int = 1,
        seed: int = 0,
    ) -> None:
        super().__init__()
        if kind not in GRAPH_KINDS:
            raise ValueError(f"unknown graph kind {kind!r}; choose one of {GRAPH_KINDS}")
        if eval_sampling not in ("full", "sample"):
            raise ValueError(f"eval_sampling must be 'full' or 'sample', got {eval_sampling!r}")
        if weighted_layers not in ("first", "all", "last"):
            raise ValueError(f"weighted_layers must be first|all|last, got {weighted_layers!r}")
        if kind != "none" and hops < 1:
            raise ValueError(f"hops must be at least 1, got {hops}")
        if kind == "gat" and attention_heads < 1:
            raise ValueError(f"attention_heads must be at least 1, got {attention_heads}")
        self.kind, self.hops, self.num_samples = kind, hops, num_samples
        self.eval_sampling, self.seed = eval_sampling, seed
        self._generators: dict[torch.device, torch.Generator] = {}
        self.layers = nn.ModuleList()
        if kind == "none":
            self._out_dim = in_dim
        elif kind == "gso":
            self._out_dim = out_dim
            self.layers.append(GSOConv(in_dim, out_dim, taps=hops))
        elif kind == "gat":
            self._out_dim = out_dim
            self.activate_last = activate_last
            dims = [in_dim] + [hidden_dim] * (hops - 1) + [out_dim]
            for d_in, d_out in zip(dims[:-1], dims[1:]):
                # edge_dim=1: towards; the self loop's is the mean of the robot's incoming.
                conv = GATv2Conv(d_in, d_out, heads=attention_heads, concat=False, edge_dim=1)
                self.layers.append(conv)
        else:
            self._out_dim = out_dim
            dims = [in_dim] + [hidden_dim] * (hops - 1) + [out_dim]
            weighted = {"first": {0}, "all": set(range(hops)), "last": {hops - 1}}[weighted_layers]
            for index, (d_in, d_out) in enumerate(zip(dims[:-1], dims[1:])):
                conv = TOKFSAGEConv(
                    d_in,
                    d_out,
                    weighted=kind == "tokf_sage" and index in weighted,
                    theta_towards=theta_towards,
                    theta_backwards=theta_backwards,
                    activation=activate_last or index < hops - 1,
                    root_weight=root_weight,
                )
                self.layers.append(conv)

    @property
    def out_dim(self) -> int:
        return self._out_dim

    def generator(self, device: torch.device) -> torch.Generator:
        """The sampling generator for ``device``, seeded with ``seed`` on first use."""
        if device not in self._generators:
            self._generators[device] = torch.Generator(device=device).manual_seed(self.seed)
        return self._generators[device]

    def sampling(self) -> bool:
        """Whether the SAGE layers sample neighbours now (training, or eval with "sample")."""
        return self.num_samples is not None and (self.training or self.eval_sampling == "sample")

    def forward(self, x: Tensor, edge_index: Tensor, towards: Tensor | None = None) -> Tensor:
        if self.kind == "none":
            return x
        if self.kind == "gso":
            return self.layers[0](x, edge_index)
        if self.kind == "gat":
            if towards is None:
                raise ValueError("graph kind 'gat' needs towards (its edge feature)")
            edge_attr = towards.to(x.dtype).unsqueeze(-1)
            for index, conv in enumerate(self.layers):
                x = conv(x, edge_index, edge_attr)
                if self.activate_last or index < len(self.layers) - 1:
                    x = functional.relu(x)
            return x
        sample = self.sampling()
        for conv in self.layers:
            mask = None
            if sample:
                generator = self.generator(edge_index.device)
                mask = sample_neighbours(edge_index, x.size(0), self.num_samples, generator)
            x = conv(x, edge_index, towards if conv.weighted else None, edge_mask=mask)
        return x

    def thetas(self) -> dict[str, float]:
        """Every weighted layer's θ, as ``{"layer<i>/theta_towards": value, ...}``."""
        return {
            f"layer{index}/{name}": getattr(conv, name).item()
            for index, conv in enumerate(self.layers)
            if getattr(conv, "weighted", False)
            for name in ("theta_towards", "theta_backwards")
        }

    def extra_repr(self) -> str:
        return f"kind={self.kind!r}, hops={self.hops}, num_samples={self.num_samples}"
