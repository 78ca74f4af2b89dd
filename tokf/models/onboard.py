"""One robot's decision, as it runs onboard: :class:`OnboardPolicy`.

A trained :class:`tokf.models.Policy` computes every agent's logits at once over the batched
communication graph. On a robot the same numbers come from its own field of view and what its
neighbours send, in ``rounds`` exchanges per step (K for GraphSAGE / TOKF and GATv2, K - 1 for
the graph filter, 0 for CNN-only):

1. ``state = encode(observation)``: its knowledge vector from its ``C x fov x fov`` view.
2. For ``round`` in ``0 .. rounds-1``: broadcast ``outgoing(round, state, num_neighbours)``;
   receive each neighbour's (``M x D``) with ``towards`` (``M`` bool: the neighbour lies in
   the robot's towards half-plane, SPEC §3); ``state = fuse(round, state, incoming, towards)``.
3. ``logits = decide(state)``: the five action scores (SPEC §1 order).

``forward(observation, incoming, towards)`` does all three given every round's incoming
messages (recorded, or in a synchronous simulation). Plain tensor code with no PyG and no
tokf inside: :func:`torch.jit.script` compiles it and :func:`torch.onnx.export` exports it
(``tokf-export``), and the files run where only torch, or only an ONNX runtime, is installed.

The arithmetic is the batched layers' (:mod:`tokf.models.graph`) written per node:
GraphSAGE's mean over the neighbours (0 with none), TOKF's factors ``2 θ / (θ_t + θ_b)``,
the graph filter's ``S = D^-1/2 A D^-1/2`` as messages pre-scaled by the sender's
``1 / sqrt(degree)`` and summed by the receiver times its own, GATv2's attention as a softmax
over the robot's neighbours and itself (its self loop's edge feature the mean of its
neighbours', as PyG fills it). Neighbour sampling is off (as in evaluation with
``eval_sampling=full``).
"""

from __future__ import annotations

import copy

import torch
from torch import Tensor, nn
from torch.nn import functional
from torch_geometric.nn import GATv2Conv

from tokf.models.graph import THETA_MIN, GSOConv, TOKFSAGEConv, sage_output
from tokf.models.policy import Policy


class _SageRound(nn.Module):
    """One TOKFSAGEConv layer for a single receiving robot."""

    def __init__(self, conv: TOKFSAGEConv) -> None:
        super().__init__()
        self.lin = conv.lin
        self.lin_root = conv.lin_root if conv.lin_root is not None else nn.Identity()
        self.root_weight = conv.root_weight
        bias = conv.bias.detach() if conv.bias is not None else torch.zeros(conv.out_channels)
        self.register_buffer("bias", bias.clone())
        self.weighted, self.activation, self.normalize = (
            conv.weighted,
            conv.activation,
            conv.normalize,
        )
        theta = torch.tensor([0.5, 0.5])
        if conv.weighted:
            theta = torch.stack([conv.theta_towards.detach(), conv.theta_backwards.detach()])
        self.register_buffer("theta", theta.clamp(min=THETA_MIN))

    def forward(self, state: Tensor, incoming: Tensor, towards: Tensor) -> Tensor:
        neighbours = self.lin(incoming)  # M x out
        if self.weighted:
            theta_t, theta_b = self.theta[0], self.theta[1]
            scale = torch.where(towards, 2 * theta_t, 2 * theta_b) / (theta_t + theta_b)
            neighbours = neighbours * scale.unsqueeze(-1)
        # No branch on the neighbour count (0 is fine: the sum is then 0), so that exporters
        # can keep it symbolic.
        count = incoming.shape[0]
        if self.root_weight:
            out = self.lin_root(state) + neighbours.sum(0) / max(count, 1)
        else:  # the robot's own term joins the mean
            out = (self.lin(state) + neighbours.sum(0)) / (count + 1)
        return sage_output(out + self.bias, self.activation, self.normalize)


def _linear(layer: nn.Module) -> nn.Linear:
    """A plain :class:`torch.nn.Linear` with ``layer``'s weights (PyG's ``Linear`` has lazy
    initialisation hooks TorchScript does not compile)."""
    weight = layer.weight.detach()
    bias = getattr(layer, "bias", None)
    plain = nn.Linear(weight.shape[1], weight.shape[0], bias=bias is not None)
    plain.weight.data.copy_(weight)
    if bias is not None:
        plain.bias.data.copy_(bias.detach())
    return plain


class _GatRound(nn.Module):
    """One GATv2Conv layer (heads averaged, a self loop whose edge feature is the mean of the
    incoming ones, as PyG adds it) for a single receiving robot."""

    def __init__(self, conv: GATv2Conv, activation: bool) -> None:
        super().__init__()
        if conv.share_weights or conv.concat or conv.res is not None:
            raise ValueError("no onboard form for GATv2 with shared weights, concat or residual")
        self.heads, self.channels = int(conv.heads), int(conv.out_channels)
        self.lin_source, self.lin_target = _linear(conv.lin_l), _linear(conv.lin_r)
        self.lin_edge = _linear(conv.lin_edge)
        self.register_buffer("att", conv.att.detach().clone().reshape(self.heads, self.channels))
        self.register_buffer("bias", conv.bias.detach().clone())
        self.negative_slope = float(conv.negative_slope)
        self.activation = activation

    def forward(self, state: Tensor, incoming: Tensor, towards: Tensor) -> Tensor:
        heads, channels = self.heads, self.channels
        edge = towards.to(state.dtype).unsqueeze(-1)  # M x 1
        # The self loop's edge feature: the mean over the neighbours (0 with none). The count
        # as a tensor, so that an exported graph keeps the neighbour count symbolic.
        count = torch.ones_like(edge[:, 0]).sum().clamp(min=1.0)
        edge = torch.cat([edge, edge.sum(0, keepdim=True) / count])  # M + 1 x 1
        senders = torch.cat([incoming, state.unsqueeze(0)])  # the neighbours, then itself
        source = self.lin_source(senders).reshape(-1, heads, channels)
        target = self.lin_target(state).reshape(1, heads, channels)
        mixed = source + target + self.lin_edge(edge).reshape(-1, heads, channels)
        scores = (functional.leaky_relu(mixed, self.negative_slope) * self.att).sum(-1)
        weights = torch.softmax(scores, dim=0)  # M + 1 x heads
        out = (source * weights.unsqueeze(-1)).sum(0).mean(0) + self.bias
        return out.relu() if self.activation else out


class OnboardPolicy(nn.Module):
    """A trained policy's per-robot decision (see the module docs for the protocol)."""

    def __init__(self, policy: Policy) -> None:
        super().__init__()
        # A frozen copy: inference only (outputs need no .detach()), the policy untouched.
        policy = copy.deepcopy(policy).eval().requires_grad_(False)
        if policy.intent is not None:  # a second exchange after the first decision: not built
            raise ValueError("no onboard form for a policy with an intent round (tokf-export)")
        graph = policy.graph
        encoder = policy.encoder
        # The encoder's layers, called directly: LiCNN.forward's any-leading-shape handling
        # is more than TorchScript can type, and one robot has one view.
        self.features, self.linear = encoder.features, encoder.linear
        self.register_buffer("input_offset", encoder.input_offset.clone())
        self.register_buffer("input_scale", encoder.input_scale.clone())
        self.normalize_input: bool = encoder.normalize
        self.head = policy.head
        self.kind: str = graph.kind
        self.sage = nn.ModuleList()
        self.gat = nn.ModuleList()
        self.gso: nn.Module = nn.Identity()
        self.gso_activation = False
        if graph.kind in ("sage", "tokf_sage"):
            self.sage.extend(_SageRound(conv) for conv in graph.layers)
            self.rounds = len(self.sage)
        elif graph.kind == "gso":
            layer: GSOConv = graph.layers[0]
            self.gso = layer.lin
            self.gso_activation = layer.activation
            self.rounds = layer.taps - 1
        elif graph.kind == "gat":
            last = len(graph.layers) - 1
            self.gat.extend(
                _GatRound(conv, graph.activate_last or index < last)
                for index, conv in enumerate(graph.layers)
            )
            self.rounds = len(self.gat)
        elif graph.kind == "none":  # CNN-only: no messages
            self.rounds = 0
        else:  # a family this per-robot form does not know: refuse, never export it wrong
            raise ValueError(f"no onboard form for graph kind {graph.kind!r} (tokf-export)")
        self.knowledge_dim = int(encoder.out_dim)

    @torch.jit.export
    def encode(self, observation: Tensor) -> Tensor:
        """The robot's state before any exchange, from its ``C x fov x fov`` view."""
        x = observation.unsqueeze(0).float()
        if self.normalize_input:
            x = (x - self.input_offset) * self.input_scale
        return self.linear(self.features(x).flatten(1))[0]

    @torch.jit.export
    def outgoing(self, round: int, state: Tensor, num_neighbours: int) -> Tensor:
        """What the robot broadcasts at ``round`` (the same to every neighbour)."""
        if self.kind == "gso":
            # The newest tap, pre-scaled by the sender's 1 / sqrt(degree).
            # (A robot with no neighbour sends nothing: the unscaled value goes nowhere.)
            last = state[-self.knowledge_dim :]
            return last / float(max(num_neighbours, 1)) ** 0.5
        return state

    @torch.jit.export
    def fuse(self, round: int, state: Tensor, incoming: Tensor, towards: Tensor) -> Tensor:
        """The state after ``round``, from the ``M x D`` messages of its ``M`` neighbours."""
        if self.kind == "gso":
            # With no neighbour the sum is 0, as S's zero row gives. The count as a tensor:
            # a Python float of it would fix the neighbour count of an exported graph.
            count = torch.ones_like(incoming[:, 0]).sum().clamp(min=1.0)
            shifted = incoming.sum(0) * count.rsqrt()
            return torch.cat([state, shifted])
        for index, layer in enumerate(self.sage):
            if index == round:
                state = layer(state, incoming, towards)
        for index, layer in enumerate(self.gat):
            if index == round:
                state = layer(state, incoming, towards)
        return state

    @torch.jit.export
    def decide(self, state: Tensor) -> Tensor:
        """The five action logits from the final state."""
        if self.kind == "gso":
            state = self.gso(state)
            if self.gso_activation:
                state = state.relu()
        return self.head(state)

    def forward(self, observation: Tensor, incoming: list[Tensor], towards: Tensor) -> Tensor:
        """Logits from the view and every round's incoming messages (``rounds`` tensors of
        ``M x D_round``, the neighbours in the same order as ``towards``)."""
        state = self.encode(observation)
        for round in range(self.rounds):
            state = self.fuse(round, state, incoming[round], towards)
        return self.decide(state)


def record_messages(
    policy: Policy, observations: Tensor, edge_index: Tensor, towards: Tensor
) -> tuple[Tensor, list[Tensor]]:
    """The batched policy's logits and what every robot broadcasts at each round.

    Returns ``(logits N x 5, [round 0: N x D_0, ...])``: robot i's incoming messages at a
    round are that round's rows of its neighbours (``edge_index[0]`` where
    ``edge_index[1] == i``), which is how :func:`tokf.export` checks an exported file.
    """
    policy = policy.eval()
    with torch.inference_mode():
        state = policy.encoder(observations)
        degree = torch.bincount(edge_index[1], minlength=observations.shape[0])
        messages = []
        graph = policy.graph
        if graph.kind in ("sage", "tokf_sage"):
            for conv in graph.layers:
                messages.append(state)
                state = conv(state, edge_index, towards if conv.weighted else None)
        elif graph.kind == "gat":  # GraphStack's attention layers, each round's input kept
            edge_attr = towards.to(state.dtype).unsqueeze(-1)
            for index, conv in enumerate(graph.layers):
                messages.append(state)
                state = conv(state, edge_index, edge_attr)
                if graph.activate_last or index < len(graph.layers) - 1:
                    state = state.relu()
        elif graph.kind == "gso":
            taps = [state]
            for _ in range(graph.layers[0].taps - 1):  # OnboardPolicy's rounds
                scaled = torch.where(
                    degree[:, None] > 0, taps[-1] / degree.clamp(min=1)[:, None].sqrt(), 0.0
                )
                messages.append(scaled)
                source, target = edge_index
                summed = torch.zeros_like(scaled).index_add_(0, target, scaled[source])
                norm = degree.clamp(min=1)[:, None].sqrt()
                taps.append(torch.where(degree[:, None] > 0, summed / norm, 0.0))
        logits = policy.forward_tensors(observations, edge_index, towards)
    return logits, messages


class OnnxDecision(nn.Module):
    """:meth:`OnboardPolicy.forward` with one input per round (ONNX takes no lists):
    ``forward(observation, [towards,] incoming_0, ..., incoming_{rounds-1}) -> logits``;
    ``towards`` only for models that read it (TOKF's weights, GATv2's edge feature), as an
    exporter fixes the shape of an input nothing reads. :attr:`input_names` names them in
    order."""

    def __init__(self, onboard: OnboardPolicy) -> None:
        super().__init__()
        self.onboard = onboard
        self.weighted = any(layer.weighted for layer in onboard.sage) or len(onboard.gat) > 0
        names = ["observation"] + (["towards"] if self.weighted else [])
        self.input_names = names + [f"incoming_{k}" for k in range(onboard.rounds)]

    def forward(self, observation: Tensor, *inputs: Tensor) -> Tensor:
        if self.weighted:
            towards, incoming = inputs[0], list(inputs[1:])
        else:
            towards, incoming = torch.zeros(0, dtype=torch.bool), list(inputs)
        return self.onboard(observation, incoming, towards)
