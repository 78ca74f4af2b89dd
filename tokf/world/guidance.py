"""Traffic guidance: distances to the goals under costs that price where robots crowd and where
they flow against each other, so that a planner ranking moves by them spreads over the floor's
aisles instead of pouring into the same one.

Entering cell ``v`` from ``u`` costs ``1 + w (c(v) + f(v -> u))``: ``c(v)`` the recent
occupancy of ``v`` (robots standing there, an exponential average over about
:data:`MEMORY_STEPS` steps) and ``f(v -> u)`` the recent flow the other way (robots that
stepped from ``v`` to ``u``), so a robot prefers, among ways home of about equal length, the
emptier one and the one others run along with it. Traffic-flow pricing in the spirit of Chen et
al. (AAAI 2024) and of Follower's crowd-avoiding costs, without any optimisation: the prices
follow the robots.

:class:`TrafficGuidance` keeps them for a batch of cases and answers distances to each robot's
goal under them, searched (Dijkstra, SciPy's) for every distinct goal from the whole map, again
every :data:`REFRESH_STEPS` steps. Who knows the counts:

- ``local=False``: every robot's cell and step, on the whole floor (global: live flow counts a
  real floor would send to every robot);
- ``local=True``: only the robots a robot can reach through the communication graph (robots
  within ``comm_radius`` of each other, relayed hop by hop): each connected component of the
  graph prices the floor from its own robots' last :data:`HISTORY_STEPS` steps, and its robots
  read fields searched under those prices. What a robot does not hear of counts as empty.

How far the search looks:

- ``window=0``: the whole map, for every distinct goal (Dijkstra, SciPy's). It suits floors of
  up to some thousands of cells times goals (:data:`MAX_TABLE`); beyond, it says so.
- ``window=r``: each robot prices only the ``(2r + 1) x (2r + 1)`` window centred on it, from
  the floor's counts inside it, every step: its distance home from a cell of the window is
  the cheapest priced way to the goal (when the goal lies inside) or to a cell of the window's
  rim plus that cell's BFS distance (beyond the rim, the floor counts as empty). Follower's
  crowd-avoiding costs work this way, inside each robot's field of view. What a robot reads is
  its own window, so the work and memory grow with the robots, not with the map times the
  goals: the guidance of 10,000 robots on LoRR's large floors. A relaxation over every window
  at once (fast sweeping, vectorized), the rim's distances from the BFS fields' store
  (:class:`tokf.world.fields.GoalFields`).
- ``highways=p``: a static part of the prices, a guidance graph read off the map's aisle
  structure (:func:`highway_against`, "crisscross" highways): a move against its lane's
  direction costs ``p`` more, so opposite flows keep to alternate aisles instead of meeting
  head on in one-cell-wide ones (Li et al.'s RHCR highways; Zhang et al., IJCAI 2024, on
  guidance graphs for PIBT). Known offline with the map: it adds no communication.
- ``blocks=k`` (with a window): beyond the rim, too, the way home is priced, coarsely: over the
  graph of the floor's ``k x k`` blocks, a move between neighbouring blocks costing ``k`` times
  the mean price of that move out of the first block's cells. A rim cell's distance is its BFS
  distance plus its block's priced distance to the goal's block minus the unpriced one
  (Dijkstra over the blocks from every goal block, every :data:`REFRESH_STEPS` steps): a crowd
  in an aisle far ahead shows at the rim facing it. The blocks' counts are the floor's
  (global).

Plain NumPy and SciPy.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from tokf.world.fields import GoalFields
from tokf.world.grid import FAR
from tokf.world.observe import communication_graph

MEMORY_STEPS = 16  # the averages' horizon: occupancy and flow of the recent past
HISTORY_STEPS = 48  # local prices: the steps of each robot's past that count ((15/16)^48 ~ 5 %)
REFRESH_STEPS = 4  # steps between searches of the fields under the latest prices
MAX_TABLE = 50_000_000  # distinct goals x cells a case may hold (float32: 200 MB)
WINDOW_SWEEPS = 2  # a window's relaxation stops after (this x its radius) rounds at most
# The four moves as (row, column) steps, and the one that undoes each.
STEPS = np.array([[-1, 0], [0, -1], [1, 0], [0, 1]], dtype=np.int64)
BACK = np.array([2, 3, 0, 1])


def highway_against(obstacles: np.ndarray) -> np.ndarray:
    """``4 x H x W`` bool: the moves (:data:`STEPS`' order) out of each cell that go against
    its lane, for one map (``H x W``).

    A row is a lane when most of its free cells have a free neighbour in the row (a warehouse's
    aisles, every row of an open floor; not a row of shelves that only vertical aisles cross),
    and likewise a column. Lanes alternate: the first row lane from the north runs east, the next
    west, and so on; the first column lane from the west runs south, the next north. Moves
    along a cell that lies in no lane go either way at one price."""
    free = ~np.asarray(obstacles, dtype=bool)
    against = np.zeros((4, *free.shape), dtype=bool)
    for axis, (forward, backward) in ((1, (3, 1)), (0, (2, 0))):  # rows: east/west; columns
        lines = free if axis == 1 else free.T
        along = np.zeros_like(lines)
        along[:, 1:] |= lines[:, 1:] & lines[:, :-1]
        along[:, :-1] |= lines[:, :-1] & lines[:, 1:]
        lane = 2 * along.sum(1) > np.maximum(lines.sum(1), 1)
        rank = np.cumsum(lane) - 1
        reverse = lane & (rank % 2 == 1)  # odd lanes run west (rows) or north (columns)
        ahead = (lane & ~reverse)[:, None] & lines
        behind = reverse[:, None] & lines
        if axis == 0:
            ahead, behind = ahead.T, behind.T
        against[backward] |= ahead  # on a lane running east, a move west is against it
        against[forward] |= behind
    return against


class TrafficGuidance:
    """Distances to the goals under traffic prices (the module's docstring) for ``B`` cases.

    ``obstacles`` ``B x H x W``; ``weight`` the ``w`` of the prices (0: the BFS distances);
    ``local``: each robot prices the floor from what its communication component knows;
    ``window`` > 0: each robot prices only the window of that radius around it, its rim's
    distances read from ``fields`` (the robots' BFS fields); ``highways`` the static price of a
    move against its lane (:func:`highway_against`). :meth:`observe` takes each step's
    positions; :meth:`at` reads distances."""

    def __init__(
        self,
        obstacles: np.ndarray,
        weight: float,
        local: bool = False,
        comm_radius: float = 7.0,
        window: int = 0,
        fields: GoalFields | None = None,
        blocks: int = 0,
        highways: float = 0.0,
    ) -> None:
        if not weight >= 0:
            raise ValueError(f"traffic weight must be >= 0, got {weight}")
        if not highways >= 0:
            raise ValueError(f"highway weight must be >= 0, got {highways}")
        if window < 0 or int(window) != window:
            raise ValueError(f"traffic window must be a radius >= 0 (0: the map), got {window}")
        if window and local:
            raise ValueError("traffic guidance: a window is priced from its own counts, not local")
        if window and fields is None:
            raise ValueError("traffic guidance: a window needs the robots' BFS fields")
        if blocks < 0 or int(blocks) != blocks or (blocks and not window):
            raise ValueError(
                f"traffic blocks price beyond a window: a side >= 1 with one, got {blocks}"
            )
        self.obstacles = np.asarray(obstacles, dtype=bool)
        self.weight = float(weight)
        self.highways = float(highways)
        self._static = (  # B x 4 x H x W: what the guidance graph adds to each move
            np.stack([highways * highway_against(grid) for grid in self.obstacles])
            if highways
            else None
        )
        self.local = bool(local)
        self.comm_radius = float(comm_radius)
        self.window = int(window)
        self.fields = fields
        self._windows: tuple[int, np.ndarray] | None = None  # (step, B x N x S x S) priced
        self.blocks = int(blocks)
        self._coarse: list[tuple[int, np.ndarray, np.ndarray] | None] = [None] * len(
            self.obstacles
        )  # per case: (step, each block's row of premiums or -1, premiums goal blocks x blocks)
        batch, height, width = self.obstacles.shape
        self.occupancy = np.zeros((batch, height, width))  # global: the averages themselves
        self.flow = np.zeros((batch, 4, height, width))  # robots leaving each cell each way
        self._history: np.ndarray | None = None  # local: B x HISTORY_STEPS x N x 2, newest first
        self._previous: np.ndarray | None = None
        self._steps = 0
        self._stale = True
        # per case: each robot's component, each component's move prices (local), the fields
        self._component: list[np.ndarray] = [np.zeros(0, dtype=np.int64)] * batch
        self._graphs: list[dict[int, csr_matrix]] = [{} for _ in range(batch)]
        self._tables: list[dict[tuple[int, int], np.ndarray]] = [{} for _ in range(batch)]
        rows, cols = np.indices((height, width))
        self._targets = rows[None] + STEPS[:, 0, None, None], cols[None] + STEPS[:, 1, None, None]

    def observe(self, positions: np.ndarray) -> None:
        """The robots stand at ``positions`` (``B x N x 2``): the prices follow."""
        positions = np.asarray(positions, dtype=np.int64)
        if self.local:
            if self._history is None or self._history.shape[2] != positions.shape[1]:
                shape = (len(positions), HISTORY_STEPS, *positions.shape[1:])
                self._history = np.full(shape, -1, dtype=np.int64)
            self._history = np.concatenate([positions[:, None], self._history[:, :-1]], axis=1)
        else:
            decay = 1.0 / MEMORY_STEPS
            cases = np.repeat(np.arange(len(positions)), positions.shape[1])
            here = np.zeros_like(self.occupancy)
            np.add.at(here, (cases, positions[..., 0].ravel(), positions[..., 1].ravel()), 1.0)
            moved = np.zeros_like(self.flow)
            if self._previous is not None and self._previous.shape == positions.shape:
                self._count_moves(moved, cases, self._previous, positions, 1.0)
            self.occupancy += decay * (here - self.occupancy)
            self.flow += decay * (moved - self.flow)
        self._previous = positions
        self._steps += 1
        if self._steps % REFRESH_STEPS == 0:
            self._stale = True

    @staticmethod
    def _count_moves(flow, cases, before, after, weight) -> None:
        """Add ``weight`` (scalar or per robot) to ``flow[case, move, cell]`` of each robot
        that stepped from ``before`` to ``after`` (``... x 2``)."""
        step = (after - before).reshape(-1, 2)
        start = before.reshape(-1, 2)
        weight = np.broadcast_to(weight, len(step))
        for move, delta in enumerate(STEPS):
            took = (step == delta).all(-1)
            np.add.at(flow, (cases[took], move, start[took, 0], start[took, 1]), weight[took])

    def keep(self, cases: np.ndarray) -> None:
        """Keep only the batch's ``cases``."""
        cases = np.asarray(cases, dtype=np.int64)
        self.obstacles = self.obstacles[cases]
        self.occupancy, self.flow = self.occupancy[cases], self.flow[cases]
        self._static = None if self._static is None else self._static[cases]
        self._previous = None if self._previous is None else self._previous[cases]
        self._history = None if self._history is None else self._history[cases]
        for name in ("_component", "_graphs", "_tables", "_coarse"):
            setattr(self, name, [getattr(self, name)[case] for case in cases.tolist()])
        self._windows = None  # searched again for the cases kept

    def costs(self, case: int, occupancy=None, flow=None) -> np.ndarray:
        """``4 x H x W``: the price of each move out of each cell (``inf`` where it leaves the
        map or enters an obstacle), from ``occupancy`` and ``flow`` (default: the global
        averages of ``case``) and the highways."""
        occupancy = self.occupancy[case] if occupancy is None else occupancy
        flow = self.flow[case] if flow is None else flow
        free = ~self.obstacles[case]
        height, width = free.shape
        rows, cols = self._targets
        inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
        r, c = np.clip(rows, 0, height - 1), np.clip(cols, 0, width - 1)
        open_ = inside & free[None] & free[r, c]
        # the flow the other way: robots leaving the target cell back towards this one
        opposite = np.stack([flow[BACK[m]][r[m], c[m]] for m in range(4)])
        price = 1.0 + self.weight * (occupancy[r, c] + opposite)
        if self._static is not None:
            price = price + self._static[case]
        return np.where(open_, price, np.inf)

    def _graph(self, case: int, price: np.ndarray) -> csr_matrix:
        """The reversed move graph of ``case`` weighted by ``price`` (Dijkstra from a goal over
        it gives the distances *to* the goal)."""
        height, width = self.obstacles.shape[1:]
        move, row, col = np.nonzero(np.isfinite(price))
        source = row * width + col
        target = (row + STEPS[move, 0]) * width + col + STEPS[move, 1]
        cells = height * width
        return csr_matrix((price[move, row, col], (target, source)), shape=(cells, cells))

    def _local_prices(self, case: int, robots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Occupancy and flow from the recent steps of ``robots`` alone (a component)."""
        decay = 1.0 / MEMORY_STEPS
        ages = decay * (1 - decay) ** np.arange(HISTORY_STEPS)
        history = self._history[case][:, robots]  # T x R x 2, newest first
        known = history[..., 0] >= 0
        occupancy = np.zeros(self.obstacles.shape[1:])
        weights = np.broadcast_to(ages[:, None], known.shape)
        np.add.at(occupancy, (history[known][:, 0], history[known][:, 1]), weights[known])
        flow = np.zeros((1, 4, *self.obstacles.shape[1:]))
        both = known[1:] & known[:-1]  # a step from age k + 1 to age k
        before, after = history[1:][both], history[:-1][both]
        step_weights = np.broadcast_to(ages[:-1, None], both.shape)[both]
        self._count_moves(flow, np.zeros(len(before), dtype=np.int64), before, after, step_weights)
        return occupancy, flow[0]

    def _refresh(self, case: int, num_agents: int) -> None:
        """New components (local) and prices for ``case``; its fields searched anew."""
        self._tables[case] = {}
        if not self.local:  # one component; its graph is priced at each search (_search)
            self._component[case] = np.zeros(num_agents, dtype=np.int64)
            return
        if self._history is None:
            raise ValueError("traffic guidance: local prices need the robots observed first")
        here = self._history[case][0]
        graph = communication_graph(here, here, self.comm_radius)
        links = coo_matrix(
            (np.ones(graph.edge_index.shape[1]), graph.edge_index), shape=(num_agents,) * 2
        )
        _, labels = connected_components(links, directed=False)
        self._component[case] = labels
        self._graphs[case] = {}
        for component in np.unique(labels).tolist():
            occupancy, flow = self._local_prices(case, np.flatnonzero(labels == component))
            self._graphs[case][component] = self._graph(case, self.costs(case, occupancy, flow))

    def _search(self, case: int, component: int, goals: list[int]) -> None:
        """The fields of ``goals`` (flat cells) for ``component`` of ``case``."""
        height, width = self.obstacles.shape[1:]
        held = len(self._tables[case]) + len(goals)
        if held * height * width > MAX_TABLE:
            raise ValueError(
                f"traffic guidance: {held} goals on a {height}x{width} map need "
                f"{held * height * width:,} distances, over {MAX_TABLE:,}"
            )
        # global prices move every step: a goal met between refreshes is searched under the
        # latest; a component's stand from its refresh (it is what its robots heard)
        graph = self._graphs[case][component] if self.local else self._graph(case, self.costs(case))
        fields = dijkstra(graph, indices=goals).astype(np.float32)
        for goal, field in zip(goals, fields):
            self._tables[case][component, goal] = field

    def at(self, goals: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``B x N x K`` float distances of each robot's cells (``rows``/``cols`` ``B x N x K``)
        to its goal (``goals`` ``B x N x 2``) under the prices; :data:`FAR` where blocked,
        unreachable or off the map."""
        goals = np.asarray(goals, dtype=np.int64)
        if self.window:
            return self._window_at(goals, rows, cols)
        num_agents = goals.shape[1]
        height, width = self.obstacles.shape[1:]
        flat_goals = goals[..., 0] * width + goals[..., 1]
        values = np.full(np.shape(rows), float(FAR))
        for case in range(len(goals)):
            if self._stale or len(self._component[case]) != num_agents:
                self._refresh(case, num_agents)
            table, component = self._tables[case], self._component[case]
            keys = list(zip(component.tolist(), flat_goals[case].tolist()))
            wanted: dict[int, list[int]] = {}
            for part, goal in dict.fromkeys(keys):
                if (part, goal) not in table:
                    wanted.setdefault(part, []).append(goal)
            for part, missing in wanted.items():
                self._search(case, part, missing)
            r, c = rows[case], cols[case]
            inside = (r >= 0) & (r < height) & (c >= 0) & (c < width)
            cell = np.where(inside, r * width + c, 0)
            field = np.stack([table[key] for key in keys])  # N x cells
            found = np.take_along_axis(field, cell.reshape(len(field), -1), axis=1)
            found = found.reshape(cell.shape)
            values[case] = np.where(inside & np.isfinite(found), found, float(FAR))
        self._stale = False
        return values

    def _window_at(self, goals: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """:meth:`at` of ``window`` guidance: the priced distances of each robot's window
        (searched once a step), :data:`FAR` outside it."""
        if self._previous is None:
            raise ValueError("traffic guidance: a window is centred on robots observed first")
        if self._windows is None or self._windows[0] != self._steps:
            self._windows = (self._steps, self._search_windows(self._previous, goals))
        values = self._windows[1]
        radius, size = self.window, 2 * self.window + 1
        centre = self._previous
        rows = np.asarray(rows) - centre[..., 0, None] + radius  # window coordinates
        cols = np.asarray(cols) - centre[..., 1, None] + radius
        inside = (rows >= 0) & (rows < size) & (cols >= 0) & (cols < size)
        flat = np.where(inside, rows * size + cols, 0)
        found = np.take_along_axis(values.reshape(*values.shape[:2], -1), flat, axis=-1)
        return np.where(inside & np.isfinite(found), found, float(FAR))

    def _search_windows(self, centres: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """``B x N x S x S`` float32: each robot's distance home from each cell of its window
        under the prices (``inf`` where blocked or unreachable); the rim and the goal keep
        their BFS distances, the inside is relaxed until it settles."""
        radius, size = self.window, 2 * self.window + 1
        static = self.fields.windows(centres, radius).astype(np.float32)  # -1: blocked
        static[static < 0] = np.inf
        batch, num_agents = centres.shape[:2]
        height, width = self.obstacles.shape[1:]
        offsets = np.arange(size) - radius
        rows = centres[..., 0, None] + offsets  # B x N x S
        cols = centres[..., 1, None] + offsets
        on_rows, on_cols = (rows >= 0) & (rows < height), (cols >= 0) & (cols < width)
        rows, cols = np.clip(rows, 0, height - 1), np.clip(cols, 0, width - 1)
        prices = np.empty((batch, num_agents, 4, size, size), dtype=np.float32)
        for case in range(batch):  # the moves' prices out of each window cell
            costs = self.costs(case).astype(np.float32)
            prices[case] = costs[:, rows[case][:, :, None], cols[case][:, None, :]].transpose(
                1, 0, 2, 3
            )
        rim = np.zeros((size, size), dtype=bool)
        rim[[0, -1]] = rim[:, [0, -1]] = True
        fixed = rim | (static == 0)  # B x N x S x S: the rim and the goal
        if self.blocks:  # beyond the rim, the blocks' prices
            for case in range(batch):
                premium = self._rim_premium(case, goals[case], rows[case], cols[case])
                static[case] = np.where(
                    rim & (static[case] > 0), static[case] + premium, static[case]
                )
        values = np.where(fixed, static, np.inf).reshape(-1, size, size)
        # No move out of a cell off the map, nor out of a pinned one (so no relaxation lowers
        # it): one masked write, in place
        off_map = ~(on_rows[..., :, None] & on_cols[..., None, :])
        np.copyto(prices, np.inf, where=(off_map | fixed)[:, :, None])
        prices = prices.reshape(-1, 4, size, size)
        # Fast sweeping: each round relaxes every window row by row from the south rim up, from
        # the north down, then column by column from each side, so a way home crosses the
        # window in one pass instead of one cell a sweep. A window settles once a round
        # changes none of its cells (most do in two or three); the settled are dropped.
        active = np.arange(len(values))
        current, held = values, prices
        inner = range(1, size - 1)
        passes = (  # (move, the order its rows or columns are relaxed in, along rows?)
            (2, inner[::-1], True),  # stepping south: from the rows nearer the south rim
            (0, inner, True),
            (3, inner[::-1], False),  # stepping east
            (1, inner, False),
        )
        for _ in range(WINDOW_SWEEPS * radius):
            before = current.copy()
            for move, lines, along_rows in passes:
                step = int(STEPS[move, 0] if along_rows else STEPS[move, 1])
                # a column pass is a row pass of the transposed windows (views: writes go through)
                axes = (0, 1, 2) if along_rows else (0, 2, 1)
                value, price = current.transpose(axes), held[:, move].transpose(axes)
                for line in lines:
                    row = value[:, line]
                    np.minimum(row, price[:, line] + value[:, line + step], out=row)
            changed = (current != before).any((1, 2))
            values[active] = current
            if not changed.any():
                break
            if not changed.all():
                active, held = active[changed], held[changed]
                current = current[changed]
        # unsettled cells (a way longer than the sweeps) keep the BFS distance
        values = np.where(np.isinf(values), static.reshape(values.shape), values)
        return values.reshape(batch, num_agents, size, size)

    def _rim_premium(
        self, case: int, goals: np.ndarray, rows: np.ndarray, cols: np.ndarray
    ) -> np.ndarray:
        """``N x S x S``: what the blocks' prices add to the way home from each window cell
        (rows, cols ``N x S`` clipped to the map) beyond the window: the priced distance between
        the cell's block and the goal's over the graph of blocks, minus the unpriced one."""
        side = self.blocks
        width = self.obstacles.shape[2]
        block_columns = -(-width // side)
        goal_blocks = goals[:, 0] // side * block_columns + goals[:, 1] // side
        held = self._coarse[case]
        if (
            held is None
            or self._steps - held[0] >= REFRESH_STEPS
            or (held[1][goal_blocks] < 0).any()
        ):
            held = self._coarse[case] = self._block_premiums(case, np.unique(goal_blocks))
        _, row_of, premiums = held
        cells = rows[:, :, None] // side * block_columns + cols[:, None, :] // side
        return premiums[row_of[goal_blocks][:, None, None], cells]

    def _block_premiums(self, case: int, goal_blocks: np.ndarray):
        """(step, each block's row of premiums or -1, premiums ``goal blocks x blocks``) for
        ``case``: Dijkstra over the graph of ``blocks x blocks`` squares, a move between
        neighbouring squares priced at the side times the mean price of that move out of the
        first square's cells, against the same graph at price 1 (the side)."""
        side = self.blocks
        height, width = self.obstacles.shape[1:]
        block_rows, block_columns = -(-height // side), -(-width // side)
        count = block_rows * block_columns
        costs = self.costs(case)  # 4 x H x W
        rows, cols = np.indices((height, width))
        block = rows // side * block_columns + cols // side
        sources, targets, weights = [], [], []
        for move, (step_row, step_col) in enumerate(STEPS.tolist()):
            open_ = np.isfinite(costs[move])
            total = np.bincount(block.ravel(), np.where(open_, costs[move], 0.0).ravel(), count)
            moves = np.bincount(block.ravel(), open_.ravel(), minlength=count)
            # an open move is inside the map: its target's block is well defined
            target_block = np.where(
                open_,
                np.clip(rows + step_row, 0, height - 1) // side * block_columns
                + np.clip(cols + step_col, 0, width - 1) // side,
                -1,
            )
            crossing = open_ & (target_block != block)
            pairs = np.unique(np.stack([block[crossing], target_block[crossing]], 1), axis=0)
            sources.append(pairs[:, 0])
            targets.append(pairs[:, 1])
            weights.append(side * total[pairs[:, 0]] / np.maximum(moves[pairs[:, 0]], 1))
        source, target = np.concatenate(sources), np.concatenate(targets)
        priced = np.concatenate(weights)
        distances = []
        for weight in (priced, np.full(len(priced), float(side))):
            # reversed: Dijkstra from a goal's block gives the distances *to* it
            graph = csr_matrix((weight, (target, source)), shape=(count, count))
            distances.append(dijkstra(graph, indices=goal_blocks))
        priced, plain = distances
        reached = np.isfinite(priced) & np.isfinite(plain)
        premiums = np.where(reached, priced - np.where(reached, plain, 0.0), 0.0)
        row_of = np.full(count, -1, dtype=np.int64)
        row_of[goal_blocks] = np.arange(len(goal_blocks))
        return self._steps, row_of, np.maximum(premiums, 0.0).astype(np.float32)
