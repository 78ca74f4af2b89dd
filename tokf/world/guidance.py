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
goal under them, searched (Dijkstra, SciPy's) for every distinct goal of a case from the whole
map, again every :data:`REFRESH_STEPS` steps. What it reads is global: every robot's cell and
last step (live flow counts, which a real floor would send as messages; the map itself is
static and known). It suits floors of up to some thousands of cells times goals
(:data:`MAX_TABLE`); beyond, it says so.

Plain NumPy and SciPy.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from tokf.world.grid import FAR

MEMORY_STEPS = 16  # the exponential averages' horizon: occupancy and flow of the recent past
REFRESH_STEPS = 4  # steps between searches of the fields under the latest prices
MAX_TABLE = 50_000_000  # distinct goals x cells a case may hold (float32: 200 MB)
# The four moves as (row, column) steps, and the one that undoes each.
STEPS = np.array([[-1, 0], [0, -1], [1, 0], [0, 1]], dtype=np.int64)
BACK = np.array([2, 3, 0, 1])


class TrafficGuidance:
    """Distances to the goals under traffic prices (the module's docstring) for ``B`` cases.

    ``obstacles`` ``B x H x W``; ``weight`` the ``w`` of the prices (0: the BFS distances).
    :meth:`observe` takes each step's positions; :meth:`at` reads distances."""

    def __init__(self, obstacles: np.ndarray, weight: float) -> None:
        if not weight >= 0:
            raise ValueError(f"traffic weight must be >= 0, got {weight}")
        self.obstacles = np.asarray(obstacles, dtype=bool)
        self.weight = float(weight)
        batch, height, width = self.obstacles.shape
        self.occupancy = np.zeros((batch, height, width))
        self.flow = np.zeros((batch, 4, height, width))  # robots leaving each cell each way
        self._previous: np.ndarray | None = None
        self._steps = 0
        self._tables: list[dict[int, np.ndarray]] = [{} for _ in range(batch)]  # goal -> field
        self._stale = True
        # every (cell, move) whose target is a free cell of the map, per case, for the graphs
        rows, cols = np.indices((height, width))
        self._targets = rows[None] + STEPS[:, 0, None, None], cols[None] + STEPS[:, 1, None, None]

    def observe(self, positions: np.ndarray) -> None:
        """The robots stand at ``positions`` (``B x N x 2``): the prices follow."""
        positions = np.asarray(positions, dtype=np.int64)
        decay = 1.0 / MEMORY_STEPS
        cases = np.repeat(np.arange(len(positions)), positions.shape[1])
        here = np.zeros_like(self.occupancy)
        np.add.at(here, (cases, positions[..., 0].ravel(), positions[..., 1].ravel()), 1.0)
        moved = np.zeros_like(self.flow)
        if self._previous is not None and self._previous.shape == positions.shape:
            step = (positions - self._previous).reshape(-1, 2)
            start = self._previous.reshape(-1, 2)
            for move, delta in enumerate(STEPS):
                took = (step == delta).all(-1)
                np.add.at(moved, (cases[took], move, start[took, 0], start[took, 1]), 1.0)
        self.occupancy += decay * (here - self.occupancy)
        self.flow += decay * (moved - self.flow)
        self._previous = positions
        self._steps += 1
        if self._steps % REFRESH_STEPS == 0:
            self._stale = True

    def keep(self, cases: np.ndarray) -> None:
        """Keep only the batch's ``cases``."""
        cases = np.asarray(cases, dtype=np.int64)
        self.obstacles, self.occupancy, self.flow = (
            self.obstacles[cases],
            self.occupancy[cases],
            self.flow[cases],
        )
        self._previous = None if self._previous is None else self._previous[cases]
        self._tables = [self._tables[case] for case in cases.tolist()]

    def costs(self, case: int) -> np.ndarray:
        """``4 x H x W``: the price of each move out of each cell (``inf`` where it leaves the
        map or enters an obstacle)."""
        free = ~self.obstacles[case]
        height, width = free.shape
        rows, cols = self._targets
        inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
        r, c = np.clip(rows, 0, height - 1), np.clip(cols, 0, width - 1)
        open_ = inside & free[None] & free[r, c]
        # the flow the other way: robots leaving the target cell back towards this one
        opposite = np.stack([self.flow[case, BACK[m]][r[m], c[m]] for m in range(4)])
        price = 1.0 + self.weight * (self.occupancy[case][r, c] + opposite)
        return np.where(open_, price, np.inf)

    def _search(self, case: int, goals: np.ndarray) -> None:
        """The fields of ``goals`` (cells, flat indices) of ``case`` under the latest prices."""
        height, width = self.obstacles.shape[1:]
        cells = height * width
        if len(goals) * cells > MAX_TABLE:
            raise ValueError(
                f"traffic guidance: {len(goals)} goals on a {height}x{width} map need "
                f"{len(goals) * cells:,} distances, over {MAX_TABLE:,}"
            )
        price = self.costs(case)
        move, row, col = np.nonzero(np.isfinite(price))
        source = row * width + col
        target = (row + STEPS[move, 0]) * width + col + STEPS[move, 1]
        # distances *to* a goal: search from it over the reversed moves
        graph = csr_matrix((price[move, row, col], (target, source)), shape=(cells, cells))
        fields = dijkstra(graph, indices=goals).astype(np.float32)
        for goal, field in zip(goals.tolist(), fields):
            self._tables[case][goal] = field

    def at(self, goals: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``B x N x K`` float distances of each robot's cells (``rows``/``cols`` ``B x N x K``)
        to its goal (``goals`` ``B x N x 2``) under the prices; :data:`FAR` where blocked,
        unreachable or off the map."""
        goals = np.asarray(goals, dtype=np.int64)
        height, width = self.obstacles.shape[1:]
        flat_goals = goals[..., 0] * width + goals[..., 1]
        values = np.full(np.shape(rows), float(FAR))
        for case in range(len(goals)):
            table = self._tables[case]
            if self._stale:
                table.clear()
            wanted = np.unique(flat_goals[case])
            missing = np.array([g for g in wanted.tolist() if g not in table], dtype=np.int64)
            if len(missing):
                self._search(case, missing)
            r, c = rows[case], cols[case]
            inside = (r >= 0) & (r < height) & (c >= 0) & (c < width)
            cell = np.where(inside, r * width + c, 0)
            field = np.stack([table[g] for g in flat_goals[case].tolist()])  # N x cells
            found = np.take_along_axis(field, cell.reshape(len(field), -1), axis=1)
            found = found.reshape(cell.shape)
            values[case] = np.where(inside & np.isfinite(found), found, float(FAR))
        self._stale = False
        return values
