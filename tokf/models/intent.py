"""A second communication round: neighbours' tentative moves (issue 19, SILLM's idea).

After the policy's first round has scored the five moves, each robot tells the robots in its
radius the move it tentatively intends (its first-round soft-max over the five) with its
knowledge vector; a robot reads every neighbour's message together with where that neighbour
stands relative to it (``p_j - p_i``, which says whether "I step west" means "into you") and
corrects its own scores. PIBT can then act on rankings that already know what the neighbours
mean to do, where the first round only knew what they see.

:class:`IntentConv` is one PyG message-passing layer: mean aggregation of
``ReLU(W_m [x_j, intent_j, p_j - p_i])`` over the neighbours, then
``logits_i + U [x_i, intent_i, mean]`` (``U`` a two-layer MLP). Its last linear layer starts
at zero, so a policy given the round starts as its first round alone.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn
from torch_geometric.nn import MessagePassing

DISPLACEMENT_DIM = 2  # (row, column) of p_j - p_i


class IntentConv(MessagePassing):
    """The intent round: first-round logits ``M x A`` -> corrected logits ``M x A``."""

    def __init__(self, knowledge_dim: int, num_actions: int, hidden_dim: int = 64) -> None:
        super().__init__(aggr="mean")
        state_dim = knowledge_dim + num_actions
        self.message_lin = nn.Linear(state_dim + DISPLACEMENT_DIM, hidden_dim)
        self.update_mlp = nn.Sequential(
            nn.Linear(state_dim + hidden_dim, hidden_dim),
            nn.ReLU(inplace=True),
            nn.Linear(hidden_dim, num_actions),
        )
        nn.init.zeros_(self.update_mlp[-1].weight)
        nn.init.zeros_(self.update_mlp[-1].bias)

    def forward(
        self, knowledge: Tensor, logits: Tensor, edge_index: Tensor, displacement: Tensor
    ) -> Tensor:
        state = torch.cat([knowledge, logits.softmax(-1)], -1)
        heard = self.propagate(edge_index, state=state, displacement=displacement.to(state.dtype))
        return logits + self.update_mlp(torch.cat([state, heard], -1))

    def message(self, state_j: Tensor, displacement: Tensor) -> Tensor:
        return self.message_lin(torch.cat([state_j, displacement], -1)).relu()
