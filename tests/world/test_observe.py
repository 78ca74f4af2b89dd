"""What an agent knows (SPEC §2): field of view and communication graph."""

from __future__ import annotations

import numpy as np
import pytest

from tokf.world import GridMap, communication_graph, field_of_view, sample_instance
from tokf.world.grid import parse_rows, random_obstacles
from tokf.world.observe import AGENT_CHANNEL, GOAL_CHANNEL, OBSTACLE_CHANNEL


def fov1(obstacles, positions, goals, radius):
    return field_of_view(obstacles, np.array([positions]), np.array([goals]), radius)[0]


def brute_force_window(obstacles: np.ndarray, positions: np.ndarray, agent: int, radius: int):
    """Obstacle and agent channels of one agent by a plain double loop."""
    height, width = obstacles.shape
    fov = 2 * radius + 1
    obstacle = np.zeros((fov, fov), dtype=np.uint8)
    others = np.zeros((fov, fov), dtype=np.uint8)
    r0, c0 = positions[agent]
    cells = {tuple(p): i for i, p in enumerate(positions.tolist())}
    for u in range(fov):
        for v in range(fov):
            r, c = r0 - radius + u, c0 - radius + v
            obstacle[u, v] = not (0 <= r < height and 0 <= c < width) or obstacles[r, c]
            others[u, v] = cells.get((r, c), agent) != agent
    return obstacle, others


def test_shape_and_dtype() -> None:
    obstacles = np.zeros((6, 7), dtype=bool)
    positions = np.array([[[0, 0], [5, 6], [2, 3]]] * 4)
    goals = np.array([[[1, 1], [0, 0], [2, 3]]] * 4)
    obs = field_of_view(obstacles, positions, goals, obs_radius=5)
    assert obs.shape == (4, 3, 3, 11, 11)
    assert obs.dtype == np.uint8
    assert set(np.unique(obs).tolist()) <= {0, 1}
    assert field_of_view(obstacles, positions, goals, obs_radius=2).shape == (4, 3, 3, 5, 5)
    assert (OBSTACLE_CHANNEL, GOAL_CHANNEL, AGENT_CHANNEL) == (0, 1, 2)


def test_outside_the_map_reads_as_obstacle() -> None:
    obstacles = np.zeros((5, 5), dtype=bool)
    obs = fov1(obstacles, [[0, 0]], [[0, 0]], radius=2)[0, OBSTACLE_CHANNEL]
    expected = np.ones((5, 5), dtype=np.uint8)
    expected[2:, 2:] = 0  # rows/cols -2 and -1 are off the map
    assert np.array_equal(obs, expected)
    obs = fov1(obstacles, [[4, 2]], [[4, 2]], radius=2)[0, OBSTACLE_CHANNEL]
    assert obs[:3].sum() == 0 and obs[3:].all()


def test_obstacles_at_the_right_offsets() -> None:
    obstacles = parse_rows(
        [
            "......",
            "..@...",
            "......",
            ".....@",
        ]
    )
    obs = fov1(obstacles, [[2, 3]], [[2, 3]], radius=1)[0, OBSTACLE_CHANNEL]
    # (1,2) is up-left of (2,3); (3,5) is outside this 3x3 window; row 3 col 2..4 is free.
    assert obs.tolist() == [[1, 0, 0], [0, 0, 0], [0, 0, 0]]
    obs = fov1(obstacles, [[2, 4]], [[2, 4]], radius=1)[0, OBSTACLE_CHANNEL]
    assert obs.tolist() == [[0, 0, 0], [0, 0, 0], [0, 0, 1]]


def test_agents_channel() -> None:
    obstacles = np.zeros((10, 10), dtype=bool)
    positions = [[5, 5], [3, 5], [5, 8], [9, 9], [6, 4]]
    obs = fov1(obstacles, positions, positions, radius=2)[:, AGENT_CHANNEL]
    me = obs[0]
    assert me[2, 2] == 0  # not itself
    assert me[0, 2] == 1  # agent 1, two rows up
    assert me[3, 1] == 1  # agent 4, one down, one left
    assert me.sum() == 2  # agent 2 is 3 columns away, agent 3 far away
    assert obs[1][4, 2] == 1 and obs[1].sum() == 1  # agent 1 sees agent 0 two rows below
    assert obs[3].sum() == 0


def test_matches_brute_force_on_random_worlds() -> None:
    rng = np.random.default_rng(0)
    for radius in (1, 3, 5):
        grid = GridMap(random_obstacles(9, 13, 0.25, rng))
        cases = [sample_instance(grid, 15, rng) for _ in range(3)]
        positions = np.stack([c.starts for c in cases])
        goals = np.stack([c.goals for c in cases])
        obs = field_of_view(grid.obstacles, positions, goals, radius)
        for b in range(3):
            for agent in range(15):
                obstacle, others = brute_force_window(grid.obstacles, positions[b], agent, radius)
                assert np.array_equal(obs[b, agent, OBSTACLE_CHANNEL], obstacle)
                assert np.array_equal(obs[b, agent, AGENT_CHANNEL], others)
                assert obs[b, agent, GOAL_CHANNEL].sum() == 1


def test_per_case_maps() -> None:
    a = np.zeros((4, 4), dtype=bool)
    b = a.copy()
    b[1, 1] = True
    positions = np.array([[[1, 2]], [[1, 2]]])
    obs = field_of_view(np.stack([a, b]), positions, positions, obs_radius=1)
    assert obs[0, 0, OBSTACLE_CHANNEL, 1, 0] == 0
    assert obs[1, 0, OBSTACLE_CHANNEL, 1, 0] == 1


def goal_cell(position, goal, radius: int, size: int = 40) -> tuple[int, int]:
    obs = fov1(np.zeros((size, size), dtype=bool), [position], [goal], radius)[0, GOAL_CHANNEL]
    cells = np.argwhere(obs)
    assert len(cells) == 1
    return tuple(cells[0].tolist())


@pytest.mark.parametrize(
    ("position", "goal", "radius", "cell"),
    [
        ((20, 20), (20, 20), 5, (5, 5)),  # on its goal: the centre
        ((20, 20), (17, 22), 5, (2, 7)),  # inside: at the offset
        ((20, 20), (25, 15), 5, (10, 0)),  # inside, on the window's corner
        ((20, 20), (0, 20), 5, (0, 5)),  # straight up, far away: top centre
        ((20, 20), (39, 20), 5, (10, 5)),  # straight down: bottom centre
        ((20, 20), (20, 0), 3, (3, 0)),  # straight left: left centre
        ((20, 20), (20, 24), 3, (3, 6)),  # just outside to the right
        ((20, 20), (10, 30), 5, (0, 10)),  # diagonal up-right: the corner
        ((20, 20), (35, 5), 5, (10, 0)),  # diagonal down-left: the corner
        ((20, 20), (0, 32), 5, (0, 8)),  # up 20, right 12: scaled by 5/20 -> (-5, 3)
        ((20, 20), (36, 12), 2, (4, 1)),  # down 16, left 8: scaled by 2/16 -> (2, -1)
        ((20, 20), (8, 24), 3, (0, 4)),  # up 12, right 4: scaled by 3/12 -> (-3, 1)
    ],
)
def test_goal_channel(position, goal, radius: int, cell) -> None:
    assert goal_cell(position, goal, radius) == cell


def test_goal_outside_is_on_the_border_in_its_direction() -> None:
    rng = np.random.default_rng(3)
    radius = 4
    for _ in range(200):
        position = rng.integers(0, 60, 2)
        goal = rng.integers(0, 60, 2)
        offset = goal - position
        u, v = goal_cell(tuple(position), tuple(goal), radius, size=60)
        if np.abs(offset).max() <= radius:
            assert (u - radius, v - radius) == tuple(offset)
            continue
        assert u in (0, 2 * radius) or v in (0, 2 * radius)  # on the border
        mark = np.array([u - radius, v - radius])
        # The larger component lands on the border; each component is 0 or has the goal's
        # sign; the mark is off the goal's direction by less than a rounding step.
        major = int(np.argmax(np.abs(offset)))
        assert mark[major] == np.sign(offset[major]) * radius
        assert ((mark == 0) | (np.sign(mark) == np.sign(offset))).all()
        cross = abs(mark[0] * offset[1] - mark[1] * offset[0]) / np.linalg.norm(offset)
        assert cross <= 0.75


# --- communication graph ------------------------------------------------------------------


def brute_force_edges(positions: np.ndarray, goals: np.ndarray, radius: float):
    """Edges (source j, target i, dx, dy, towards) by a plain double loop over one case."""
    edges = set()
    for i in range(len(positions)):
        for j in range(len(positions)):
            if i == j:
                continue
            d = positions[j] - positions[i]
            if np.hypot(*d) <= radius:
                towards = int(d @ (goals[i] - positions[i])) >= 0
                edges.add((j, i, int(d[0]), int(d[1]), bool(towards)))
    return edges


def graph_edges(graph) -> set:
    return {
        (int(s), int(t), int(d[0]), int(d[1]), bool(w))
        for (s, t), d, w in zip(graph.edge_index.T, graph.displacement, graph.towards)
    }


def test_graph_hand_case() -> None:
    positions = np.array([[0, 0], [0, 7], [5, 5], [6, 5], [20, 20]])
    goals = np.array([[0, 9], [0, 0], [5, 5], [0, 5], [0, 0]])
    graph = communication_graph(positions, goals, comm_radius=7)
    assert graph.num_nodes == 5
    assert graph.edge_index.dtype == np.int64 and graph.edge_index.shape[0] == 2
    edges = graph_edges(graph)
    # 0-1 at distance 7 (inclusive); 0-2 at sqrt(50) > 7; 2-3 at 1; 1-2 at sqrt(29); 1-3 at
    # sqrt(40); 0-3 at sqrt(61) > 7; agent 4 is alone.
    pairs = {(s, t) for s, t, *_ in edges}
    assert pairs == {(0, 1), (1, 0), (1, 2), (2, 1), (1, 3), (3, 1), (2, 3), (3, 2)}
    # The message from 1 to 0: displacement p_1 - p_0 = (0, 7); 0's goal is to the right.
    assert (1, 0, 0, 7, True) in edges
    # 0 seen from 1: (0, -7); 1's goal (0,0) is to the left: towards.
    assert (0, 1, 0, -7, True) in edges
    # 2 seen from 1: (5, -2); 1's goal direction (0, -7): dot 14 >= 0.
    assert (2, 1, 5, -2, True) in edges
    # 3 seen from 2: agent 2 is on its goal, so everything counts as towards.
    assert (3, 2, 1, 0, True) in edges
    # 2 seen from 3: (-1, 0); 3's goal is up (-6, 0): towards. 1 seen from 3: (-6, 2): towards.
    assert (2, 3, -1, 0, True) in edges
    assert (3, 1, 6, -2, True) in edges
    # Neighbours behind: each agent's goal points away from the other.
    behind = communication_graph(np.array([[5, 5], [7, 5]]), np.array([[0, 5], [9, 5]]), 3)
    assert graph_edges(behind) == {(1, 0, 2, 0, False), (0, 1, -2, 0, False)}
    # Orthogonal neighbour: dot product 0 counts as towards.
    side = communication_graph(np.array([[5, 5], [5, 7]]), np.array([[0, 5], [5, 7]]), 3)
    assert (1, 0, 0, 2, True) in graph_edges(side)


def test_graph_sorted_by_target_then_source() -> None:
    rng = np.random.default_rng(0)
    positions = rng.permutation(100)[:20]
    positions = np.stack([positions // 10, positions % 10], -1)
    graph = communication_graph(positions, positions, comm_radius=3)
    keys = graph.edge_index[1] * 1000 + graph.edge_index[0]
    assert (np.diff(keys) > 0).all()


def test_graph_matches_brute_force_batched() -> None:
    rng = np.random.default_rng(1)
    batch, num_agents = 5, 25
    grid = GridMap(random_obstacles(15, 15, 0.1, rng))
    cases = [sample_instance(grid, num_agents, rng) for _ in range(batch)]
    positions = np.stack([c.starts for c in cases])
    goals = np.stack([c.goals for c in cases])
    for radius in (0.5, 1.0, 2.5, 7.0, 30.0):
        graph = communication_graph(positions, goals, comm_radius=radius)
        assert graph.num_nodes == batch * num_agents
        assert graph.displacement.shape == (graph.edge_index.shape[1], 2)
        assert graph.towards.dtype == bool
        assert (graph.edge_index[0] != graph.edge_index[1]).all()  # no self loops
        case_of = graph.edge_index // num_agents
        assert (case_of[0] == case_of[1]).all()  # no edge between cases
        for b in range(batch):
            expected = {
                (s + b * num_agents, t + b * num_agents, dx, dy, w)
                for s, t, dx, dy, w in brute_force_edges(positions[b], goals[b], radius)
            }
            mine = {e for e in graph_edges(graph) if e[1] // num_agents == b}
            assert mine == expected
        if radius == 30.0:
            assert graph.edge_index.shape[1] == batch * num_agents * (num_agents - 1)
        if radius == 0.5:
            assert graph.edge_index.shape[1] == 0


def test_graph_single_case_input() -> None:
    positions = np.array([[0, 0], [0, 1]])
    graph = communication_graph(positions, positions, 1.0)
    assert graph.num_nodes == 2
    assert graph.edge_index.tolist() == [[1, 0], [0, 1]]
    assert graph.displacement.tolist() == [[0, 1], [0, -1]]
    assert graph.towards.tolist() == [True, True]


def test_permutation_equivariance() -> None:
    rng = np.random.default_rng(4)
    batch, num_agents, radius = 3, 18, 4
    grid = GridMap(random_obstacles(12, 12, 0.1, rng))
    cases = [sample_instance(grid, num_agents, rng) for _ in range(batch)]
    positions = np.stack([c.starts for c in cases])
    goals = np.stack([c.goals for c in cases])
    perm = rng.permutation(num_agents)  # new agent k is old agent perm[k]
    inverse = np.argsort(perm)

    obs = field_of_view(grid.obstacles, positions, goals, radius)
    obs_p = field_of_view(grid.obstacles, positions[:, perm], goals[:, perm], radius)
    assert np.array_equal(obs_p, obs[:, perm])

    def relabel(node: int) -> int:
        b, i = divmod(node, num_agents)
        return b * num_agents + int(inverse[i])

    graph = communication_graph(positions, goals, 7.0)
    graph_p = communication_graph(positions[:, perm], goals[:, perm], 7.0)
    relabelled = {(relabel(s), relabel(t), dx, dy, w) for s, t, dx, dy, w in graph_edges(graph)}
    assert relabelled == graph_edges(graph_p)
    assert len(relabelled) > 0


def test_cost_to_go_channel_is_the_relative_bfs_distance_over_the_window() -> None:
    from tokf.world.grid import distance_fields
    from tokf.world.observe import COST_TO_GO_CLIP

    rows = [".....", ".@@@.", ".....", ".....", "....."]
    obstacles = GridMap.from_rows(rows).obstacles[None]
    positions, goals = np.array([[[2, 2]]]), np.array([[[0, 2]]])
    distances = distance_fields(obstacles, goals)
    view = field_of_view(obstacles, positions, goals, 2, distances)
    assert view.shape == (1, 1, 4, 5, 5)
    assert np.array_equal(view[:, :, :3], field_of_view(obstacles, positions, goals, 2))
    relative = view[0, 0, 3].astype(int) - COST_TO_GO_CLIP
    # From (2, 2), 6 steps from the goal: left and right shorten the path (5), down lengthens
    # it (7); the wall above reads "as far as it gets".
    assert relative[2, 1] == relative[2, 3] == -1 and relative[3, 2] == 1 and relative[2, 2] == 0
    assert (relative[1, 1:4] == COST_TO_GO_CLIP).all()
    # Fields padded once for the window (what a rollout keeps) give the same observation.
    padded = distance_fields(obstacles, goals, pad=2)
    assert np.array_equal(field_of_view(obstacles, positions, goals, 2, padded), view)
    # One distance field shared by a batch of steps gives the same windows as per-step copies.
    steps = np.array([[[2, 2]], [[3, 1]]])
    shared = field_of_view(obstacles[0], steps, np.broadcast_to(goals, steps.shape), 2, distances)
    copied = field_of_view(obstacles[0], steps, np.broadcast_to(goals, steps.shape), 2,
                           np.repeat(distances, 2, axis=0))
    assert np.array_equal(shared, copied)


@pytest.mark.parametrize("comm_radius", [0.0, 1.0, 2.5, 7.0])
def test_the_spatial_hash_finds_the_dense_graph(comm_radius) -> None:
    from tokf.world.observe import _bucket_pairs, _dense_pairs

    rng = np.random.default_rng(11)
    cells = rng.permutation(40 * 60)[: 2 * 300].reshape(2, 300)
    positions = np.stack([cells // 60, cells % 60], axis=-1)  # distinct cells per case
    dense = _dense_pairs(positions, comm_radius)
    bucket = _bucket_pairs(positions, comm_radius)
    assert all((a == b).all() for a, b in zip(dense, bucket))
    assert comm_radius < 1 or len(dense[0]) > 0
