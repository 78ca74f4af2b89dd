"""The policy family (SPEC §3): CNN encoder -> graph layers -> head -> 5 action logits."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

from torch import Tensor, nn

from tokf.models.encoder import LI_CHANNELS, LiCNN
from tokf.models.graph import GraphKind, GraphStack
from tokf.models.intent import IntentConv
from tokf.world.observe import COST_TO_GO_CLIP

NUM_ACTIONS = 5


class Policy(nn.Module):
    """Per-agent action logits from the agents' fields of view and the communication graph.

    ``encoder`` maps each agent's observation to a knowledge vector, ``graph`` mixes the
    vectors of neighbouring agents, ``head`` maps the result to :data:`NUM_ACTIONS` logits.
    ``intent`` (optional, :class:`tokf.models.intent.IntentConv`) is a second communication
    round: each agent hears its neighbours' tentative moves (the first logits) and where they
    stand, and corrects its own. Every agent's output depends only on its own observation and
    its neighbours' messages.
    """

    def __init__(
        self,
        encoder: nn.Module,
        graph: GraphStack,
        head: nn.Module,
        intent: IntentConv | None = None,
    ) -> None:
        super().__init__()
        self.encoder, self.graph, self.head, self.intent = encoder, graph, head, intent

    def for_inference(self) -> Policy:
        """A copy for deciding, not training (eval mode; the encoder's
        :meth:`LiCNN.for_inference` where it has one): the same logits to float rounding."""
        encoder = self.encoder
        encoder = encoder.for_inference() if hasattr(encoder, "for_inference") else encoder
        return Policy(encoder, self.graph, self.head, self.intent).eval()

    def forward(self, data) -> Tensor:
        """Logits ``M x 5`` for a PyG ``Data``/``Batch`` with ``x``, ``edge_index``, ``towards``
        (and ``displacement``, ``E x 2`` ``p_j - p_i``, for a policy with an intent round).

        ``data.x`` holds the ``M x 3 x fov x fov`` observations (uint8 or float); ``towards``
        may be absent for models that do not weight neighbours.
        """
        return self.round_logits(data)[-1]

    def round_logits(self, data) -> list[Tensor]:
        """Each communication round's logits, the last the policy's (what training fits)."""
        return self.rounds_of_tensors(
            data.x,
            data.edge_index,
            getattr(data, "towards", None),
            getattr(data, "displacement", None),
        )

    def forward_tensors(
        self,
        observations: Tensor,
        edge_index: Tensor,
        towards: Tensor | None = None,
        displacement: Tensor | None = None,
    ) -> Tensor:
        """The same as :meth:`forward` on plain tensors."""
        return self.rounds_of_tensors(observations, edge_index, towards, displacement)[-1]

    def rounds_of_tensors(
        self,
        observations: Tensor,
        edge_index: Tensor,
        towards: Tensor | None = None,
        displacement: Tensor | None = None,
    ) -> list[Tensor]:
        """The same as :meth:`round_logits` on plain tensors."""
        knowledge = self.encoder(observations)
        logits = [self.head(self.graph(knowledge, edge_index, towards))]
        if self.intent is not None:
            if displacement is None:
                raise ValueError(
                    "a policy with an intent round needs each edge's displacement p_j - p_i"
                )
            logits.append(self.intent(knowledge, logits[0], edge_index, displacement))
        return logits

    def thetas(self) -> dict[str, float]:
        """Every TOKF layer's θ for logging, ``{"layer0/theta_towards": ..., ...}``."""
        return self.graph.thetas()


def mlp_head(in_dim: int, hidden: Sequence[int] = (), out_dim: int = NUM_ACTIONS) -> nn.Module:
    """A Linear (the paper's soft-max head, the soft-max living in the loss), or an MLP."""
    dims = [in_dim, *hidden]
    layers: list[nn.Module] = []
    for d_in, d_out in zip(dims[:-1], dims[1:]):
        layers += [nn.Linear(d_in, d_out), nn.ReLU(inplace=True)]
    layers.append(nn.Linear(dims[-1], out_dim))
    return layers[0] if len(layers) == 1 else nn.Sequential(*layers)


def build_policy(
    graph: GraphKind = "tokf_sage",
    hops: int = 3,
    fov: int = 11,
    cnn_channels: Sequence[int] = LI_CHANNELS,
    knowledge_dim: int = 128,
    hidden_dim: int = 128,
    graph_out_dim: int = 7,
    num_samples: int | None = 5,
    eval_sampling: Literal["full", "sample"] = "full",
    weighted_layers: Literal["first", "all", "last"] = "first",
    theta_towards: float = 0.5,
    theta_backwards: float = 0.5,
    head_hidden: Sequence[int] = (),
    root_weight: bool = True,
    activate_last: bool = False,
    attention_heads: int = 1,
    seed: int = 0,
    cost_to_go: bool = False,
    intent_round: bool = False,
    intent_dim: int = 64,
) -> Policy:
    """A :class:`Policy` of the family from flat hyper-parameters (the Hydra model config).

    ``graph`` is ``none`` (CNN-only), ``gso``, ``sage``, ``tokf_sage`` or ``gat``; ``hops`` is K
    (filter taps for gso, layers for the SAGE and attention kinds; ignored for none);
    ``attention_heads`` the heads of each ``gat`` layer. ``graph_out_dim`` is the graph
    part's output size (the paper's 7), unused for none, whose head reads the knowledge vector.
    ``cost_to_go`` reads a fourth observation channel, the cost-to-go (decoded to [-1, 1]).
    ``intent_round`` adds the second communication round of neighbours' tentative moves
    (:class:`tokf.models.intent.IntentConv`, ``intent_dim`` wide).
    """
    channels = tuple(cnn_channels)
    scale = offset = None
    if cost_to_go:
        channels = (4, *channels[1:])
        offset = (0.0, 0.0, 0.0, float(COST_TO_GO_CLIP))
        scale = (1.0, 1.0, 1.0, 1.0 / COST_TO_GO_CLIP)
    encoder = LiCNN(
        fov=fov, channels=channels, out_dim=knowledge_dim, input_offset=offset, input_scale=scale
    )
    stack = GraphStack(
        kind=graph,
        in_dim=knowledge_dim,
        hidden_dim=hidden_dim,
        out_dim=graph_out_dim,
        hops=hops,
        num_samples=num_samples,
        eval_sampling=eval_sampling,
        weighted_layers=weighted_layers,
        theta_towards=theta_towards,
        theta_backwards=theta_backwards,
        root_weight=root_weight,
        activate_last=activate_last,
        attention_heads=attention_heads,
        seed=seed,
    )
    head = mlp_head(stack.out_dim, tuple(head_hidden))
    intent = IntentConv(knowledge_dim, NUM_ACTIONS, intent_dim) if intent_round else None
    return Policy(encoder, stack, head, intent)
