"""The graph layers: neighbour sampling, TOKF/GraphSAGE weighting, the GSO filter."""

from __future__ import annotations

import math

import pytest
import torch

from tokf.models import GraphStack, GSOConv, TOKFSAGEConv, sample_neighbours


def random_graph(num_nodes: int, num_edges: int, seed: int = 0) -> tuple[torch.Tensor, ...]:
    """A random directed graph without self loops and a random ``towards`` mask."""
    g = torch.Generator().manual_seed(seed)
    source = torch.randint(0, num_nodes, (num_edges,), generator=g)
    target = (source + torch.randint(1, num_nodes, (num_edges,), generator=g)) % num_nodes
    towards = torch.rand(num_edges, generator=g) < 0.5
    return torch.stack([source, target]), towards


def tokf_and_sage(theta_t: float, theta_b: float, d_in: int = 6, d_out: int = 4):
    torch.manual_seed(0)
    tokf = TOKFSAGEConv(d_in, d_out, weighted=True, theta_towards=theta_t, theta_backwards=theta_b)
    sage = TOKFSAGEConv(d_in, d_out, weighted=False)
    sage.load_state_dict(tokf.state_dict(), strict=False)  # the same W and bias
    return tokf, sage


# --- neighbour sampling -------------------------------------------------------------------


def test_sampling_caps_every_target_and_keeps_small_neighbourhoods() -> None:
    edge_index, _ = random_graph(30, 400)
    degree = torch.bincount(edge_index[1], minlength=30)
    for k in (0, 1, 3, 5, 100):
        keep = sample_neighbours(edge_index, 30, k, torch.Generator().manual_seed(k))
        kept = torch.bincount(edge_index[1, keep], minlength=30)
        assert torch.equal(kept, degree.clamp(max=k))
    assert sample_neighbours(edge_index, 30, None).all()


def test_sampling_handles_no_edges_and_isolated_targets() -> None:
    empty = torch.zeros(2, 0, dtype=torch.long)
    assert sample_neighbours(empty, 4, 5).shape == (0,)
    edge_index = torch.tensor([[1, 2, 3], [0, 0, 0]])  # nodes 1..3 receive nothing
    assert sample_neighbours(edge_index, 4, 2).sum() == 2


def test_sampling_is_uniform_without_replacement() -> None:
    # One target with 10 incoming edges, 3 kept: every edge is kept with probability 0.3.
    edge_index = torch.stack([torch.arange(1, 11), torch.zeros(10, dtype=torch.long)])
    g = torch.Generator().manual_seed(0)
    draws = torch.stack([sample_neighbours(edge_index, 11, 3, g) for _ in range(4000)])
    assert (draws.sum(1) == 3).all()  # without replacement: always exactly 3 distinct edges
    frequency = draws.float().mean(0)
    assert (frequency - 0.3).abs().max() < 0.04  # std is 0.007 per edge


def test_sampling_is_deterministic_for_a_seed() -> None:
    edge_index, _ = random_graph(20, 300)

    def draw(seed: int) -> torch.Tensor:
        return sample_neighbours(edge_index, 20, 3, torch.Generator().manual_seed(seed))

    assert torch.equal(draw(7), draw(7))
    assert not torch.equal(draw(7), draw(8))


# --- TOKF / GraphSAGE layer ---------------------------------------------------------------


@pytest.mark.parametrize("theta", [0.5, 0.1, 1.0, 3.7])
def test_tokf_with_equal_thetas_is_exactly_graphsage(theta: float) -> None:
    edge_index, towards = random_graph(12, 40)
    x = torch.randn(12, 6)
    tokf, sage = tokf_and_sage(theta, theta)
    torch.testing.assert_close(tokf(x, edge_index, towards), sage(x, edge_index))


def test_tokf_with_unequal_thetas_differs_from_graphsage() -> None:
    edge_index, towards = random_graph(12, 40)
    x = torch.randn(12, 6)
    tokf, sage = tokf_and_sage(0.506, 0.312)
    assert not torch.allclose(tokf(x, edge_index, towards), sage(x, edge_index))


def test_hand_computed_three_node_weighting() -> None:
    # θ_t = 0.75, θ_b = 0.25: s_towards = 2·0.75/1 = 1.5, s_backwards = 2·0.25/1 = 0.5.
    x = torch.tensor([[1.0, 0.0], [0.0, 2.0], [3.0, 1.0]])
    # 1 -> 0 towards, 2 -> 0 backwards, 0 -> 1 backwards; node 2 receives nothing.
    edge_index = torch.tensor([[1, 2, 0], [0, 0, 1]])
    towards = torch.tensor([True, False, False])
    layer = TOKFSAGEConv(
        2, 2, theta_towards=0.75, theta_backwards=0.25, normalize=False, bias=False
    )
    with torch.no_grad():
        layer.lin.weight.copy_(torch.eye(2))
    # node 0: ([1,0] + 1.5·[0,2] + 0.5·[3,1]) / 3 = [2.5, 3.5] / 3
    # node 1: ([0,2] + 0.5·[1,0]) / 2 = [0.25, 1]
    # node 2: itself, [3, 1]
    expected = torch.tensor([[2.5 / 3, 3.5 / 3], [0.25, 1.0], [3.0, 1.0]])
    torch.testing.assert_close(layer(x, edge_index, towards), expected)
    layer.normalize = True
    norms = torch.tensor([math.sqrt(2.5**2 + 3.5**2) / 3, math.sqrt(0.25**2 + 1), math.sqrt(10)])
    torch.testing.assert_close(layer(x, edge_index, towards), expected / norms[:, None])
    # σ = ReLU: a negated W zeroes every (all-positive) row, and normalising zero stays zero.
    with torch.no_grad():
        layer.lin.weight.copy_(-torch.eye(2))
    assert torch.equal(layer(x, edge_index, towards), torch.zeros(3, 2))


def test_thetas_get_gradients_only_where_weighting_applies() -> None:
    edge_index, towards = random_graph(12, 40)
    torch.manual_seed(0)  # not the RNG state the tests before left (it differs by CPU too)
    x = torch.randn(12, 8)
    # 16 outputs, not 3: after ReLU and normalisation a 3-wide row is often one-hot, a point
    # where every gradient vanishes, and whether it is depends on the draw.
    stack = GraphStack("tokf_sage", in_dim=8, hidden_dim=8, out_dim=16, hops=3).eval()
    # Not a function of the norms alone: the rows are unit vectors after normalisation.
    (stack(x, edge_index, towards) * torch.randn(12, 16)).sum().backward()
    weighted = [conv.weighted for conv in stack.layers]
    assert weighted == [True, False, False]
    layer = stack.layers[0]
    assert layer.theta_towards.grad.abs() > 0 and layer.theta_backwards.grad.abs() > 0
    assert set(stack.thetas()) == {"layer0/theta_towards", "layer0/theta_backwards"}
    for kind, layers in (("sage", "all"), ("tokf_sage", "last")):
        stack = GraphStack(kind, in_dim=8, out_dim=3, hops=2, weighted_layers=layers)
        names = {name for name, _ in stack.named_parameters() if "theta" in name}
        assert names == (
            set() if kind == "sage" else {"layers.1.theta_towards", "layers.1.theta_backwards"}
        )


def test_reset_parameters_restores_the_initial_thetas() -> None:
    layer = TOKFSAGEConv(4, 4, theta_towards=0.3, theta_backwards=0.9)
    with torch.no_grad():
        layer.theta_towards.fill_(5.0)
    layer.reset_parameters()
    assert layer.theta_towards.item() == pytest.approx(0.3)
    assert layer.theta_backwards.item() == pytest.approx(0.9)


def test_edge_mask_equals_dropping_the_edges() -> None:
    edge_index, towards = random_graph(12, 40)
    x = torch.randn(12, 6)
    tokf, _ = tokf_and_sage(0.7, 0.2)
    mask = torch.rand(40, generator=torch.Generator().manual_seed(1)) < 0.5
    torch.testing.assert_close(
        tokf(x, edge_index, towards, edge_mask=mask), tokf(x, edge_index[:, mask], towards[mask])
    )


def test_isolated_nodes_see_only_themselves() -> None:
    x = torch.randn(4, 6)
    edge_index = torch.tensor([[0, 1], [1, 0]])  # nodes 2 and 3 are isolated
    tokf, _ = tokf_and_sage(0.8, 0.1)
    out = tokf(x, edge_index, torch.tensor([True, False]))
    assert torch.isfinite(out).all()
    self_only = torch.nn.functional.normalize(tokf.lin(x[2:]).add(tokf.bias).relu(), dim=-1)
    torch.testing.assert_close(out[2:], self_only)
    none = tokf(x, torch.zeros(2, 0, dtype=torch.long), torch.zeros(0, dtype=torch.bool))
    torch.testing.assert_close(none[2:], self_only)


def test_weighted_layer_demands_towards() -> None:
    with pytest.raises(ValueError, match="towards"):
        TOKFSAGEConv(4, 4)(torch.randn(3, 4), torch.tensor([[0], [1]]))


# --- GSO ----------------------------------------------------------------------------------


def test_gso_with_one_tap_ignores_edges() -> None:
    x = torch.randn(5, 6)
    gso = GSOConv(6, 3, taps=1)
    edge_index, _ = random_graph(5, 12)
    torch.testing.assert_close(gso(x, edge_index), gso(x, torch.zeros(2, 0, dtype=torch.long)))


@pytest.mark.parametrize("taps", [2, 3])
def test_gso_matches_the_dense_filter(taps: int) -> None:
    # Two connected nodes and an isolated third; and a star 3-4, 3-5 with degrees 2, 1, 1.
    edge_index = torch.tensor([[0, 1, 3, 4, 3, 5], [1, 0, 4, 3, 5, 3]])
    adjacency = torch.zeros(6, 6)
    adjacency[edge_index[1], edge_index[0]] = 1.0
    degree = adjacency.sum(1)
    inv_sqrt = torch.where(degree > 0, degree.rsqrt(), torch.zeros(()))
    shift = inv_sqrt[:, None] * adjacency * inv_sqrt[None, :]
    assert shift[0, 1] == 1 and shift[3, 4] == pytest.approx(1 / math.sqrt(2))
    x = torch.randn(6, 4)
    gso = GSOConv(4, 3, taps=taps, activation=False)
    expected = sum(torch.linalg.matrix_power(shift, k) @ x @ gso.tap(k) for k in range(taps))
    torch.testing.assert_close(gso(x, edge_index), expected + gso.lin.bias)
    torch.testing.assert_close(gso(x, edge_index)[2], x[2] @ gso.tap(0) + gso.lin.bias)


def test_root_weight_layer_by_hand() -> None:
    """σ(W_r x_i + W · mean_j s_ij x_j + b), normalised; isolated nodes keep W_r x_i + b."""
    conv = TOKFSAGEConv(2, 2, weighted=True, theta_towards=0.75, theta_backwards=0.25,
                        root_weight=True)
    with torch.no_grad():
        conv.lin.weight.copy_(torch.eye(2))
        conv.lin_root.weight.copy_(2 * torch.eye(2))
        conv.bias.zero_()
    x = torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    # Node 0 hears node 1 (towards, factor 1.5) and node 2 (backwards, factor 0.5).
    edge_index = torch.tensor([[1, 2], [0, 0]])
    towards = torch.tensor([True, False])
    out = conv(x, edge_index, towards)
    node0 = torch.tensor([2.0, 0.0]) + (1.5 * x[1] + 0.5 * x[2]) / 2
    assert torch.allclose(out[0], node0 / node0.norm())
    assert torch.allclose(out[1], x[1])  # isolated: 2 x_1, normalised
    assert torch.allclose(out[2], x[2] / x[2].norm())


def test_root_weight_tokf_equals_sage_when_thetas_match() -> None:
    torch.manual_seed(3)
    tokf = TOKFSAGEConv(4, 3, weighted=True, theta_towards=0.8, theta_backwards=0.8,
                        root_weight=True)
    sage = TOKFSAGEConv(4, 3, weighted=False, root_weight=True)
    sage.load_state_dict({k: v for k, v in tokf.state_dict().items() if "theta" not in k})
    x = torch.randn(6, 4)
    edge_index = torch.tensor([[0, 1, 2, 3, 4, 5, 1], [1, 0, 1, 2, 2, 0, 5]])
    towards = torch.tensor([True, False, True, False, False, True, True])
    assert torch.allclose(tokf(x, edge_index, towards), sage(x, edge_index))
    with torch.no_grad():
        tokf.theta_backwards.fill_(0.1)
    assert not torch.allclose(tokf(x, edge_index, towards), sage(x, edge_index))


@pytest.mark.parametrize("root_weight", [False, True])
def test_large_graphs_aggregate_as_one_sparse_product_with_the_same_result(
    root_weight, monkeypatch
) -> None:
    from tokf.models import graph

    torch.manual_seed(3)
    conv = TOKFSAGEConv(8, 6, weighted=True, theta_towards=0.8, theta_backwards=0.3,
                        root_weight=root_weight)
    x = torch.randn(40, 8)
    edge_index = torch.randint(0, 40, (2, 300))
    edge_index = edge_index[:, edge_index[0] != edge_index[1]]
    edge_index[1, :5] = 39  # a node with several incoming edges; others none
    towards = torch.rand(edge_index.size(1)) > 0.5
    per_edge = conv(x, edge_index, towards)
    monkeypatch.setattr(graph, "SPARSE_MIN_EDGES", 0)
    with torch.no_grad():
        sparse = conv(x, edge_index, towards)
    assert torch.allclose(per_edge, sparse, atol=1e-6)
    conv(x, edge_index, towards).sum().backward()  # training keeps the per-edge messages
    assert conv.theta_towards.grad is not None


def test_attention_reads_the_neighbours_and_the_half_plane() -> None:
    edge_index, towards = random_graph(12, 40)
    torch.manual_seed(0)
    x = torch.randn(12, 8)
    stack = GraphStack("gat", in_dim=8, hidden_dim=8, out_dim=4, hops=2).eval()
    out = stack(x, edge_index, towards)
    assert out.shape == (12, 4) and torch.isfinite(out).all()
    # A receiver's output moves with a neighbour's knowledge and with the half-plane flag.
    target = int(edge_index[1, 0])
    moved = x.clone()
    moved[int(edge_index[0, 0])] += 1.0
    assert not torch.allclose(stack(moved, edge_index, towards)[target], out[target])
    assert not torch.allclose(stack(x, edge_index, ~towards), out)
    # Without edges each robot attends to itself alone.
    alone = stack(x, torch.zeros(2, 0, dtype=torch.long), torch.zeros(0, dtype=torch.bool))
    torch.testing.assert_close(alone[:3], stack(x[:3], torch.zeros(2, 0, dtype=torch.long),
                                                torch.zeros(0, dtype=torch.bool)))
    (stack(x, edge_index, towards) ** 2).sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in stack.parameters())
    assert stack.thetas() == {}
    with pytest.raises(ValueError, match="gat.*towards"):
        stack(x, edge_index)
    with pytest.raises(ValueError, match="attention_heads"):
        GraphStack("gat", attention_heads=0)
