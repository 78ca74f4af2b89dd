"""Grid maps: MovingAI I/O, ASCII rows, random maps, connectivity and BFS distance fields.

A map is an ``H x W`` boolean array, ``True`` for an obstacle. :class:`GridMap` wraps one and
caches what path finding asks for again and again (the distance field to each goal).
Positions are ``(row, col)``, row 0 at the top, as the rows of a MovingAI file read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tokf.io import atomic_write_text

# The five actions of the world, in the paper's order: up, left, down, right, idle.
ACTIONS = np.array([[-1, 0], [0, -1], [1, 0], [0, 1], [0, 0]], dtype=np.int64)
ACTION_NAMES = ("up", "left", "down", "right", "idle")
IDLE = 4

FREE_CHARS = frozenset(".GSE")  # E, S: the League of Robot Runners' emitters, service points
BLOCKED_CHARS = frozenset("@OTW#")
UNREACHABLE = -1
FAR = 1 << 30  # a distance beyond any path: blocked, unreachable or off-map cells ranked last


class MapFormatError(ValueError):
    """A map file or map text that does not follow the MovingAI / ASCII format."""


class GridMap:
    """An obstacle grid with cached BFS distance fields.

    ``obstacles[r, c]`` is True where the cell is blocked. Instances are treated as immutable:
    the array is copied and made read-only.
    """

    def __init__(self, obstacles: np.ndarray, name: str = "") -> None:
        obstacles = np.asarray(obstacles)
        if obstacles.ndim != 2 or obstacles.size == 0:
            raise MapFormatError(
                f"a map must be a non-empty 2-D array, got shape {obstacles.shape}"
            )
        self.obstacles = np.array(obstacles, dtype=bool)
        self.obstacles.flags.writeable = False
        self.name = name
        self._distance_cache: dict[tuple[int, int], np.ndarray] = {}

    @property
    def height(self) -> int:
        return self.obstacles.shape[0]

    @property
    def width(self) -> int:
        return self.obstacles.shape[1]

    @property
    def shape(self) -> tuple[int, int]:
        return self.obstacles.shape

    def __repr__(self) -> str:
        return f"GridMap({self.height}x{self.width}, obstacles={int(self.obstacles.sum())})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GridMap) and np.array_equal(self.obstacles, other.obstacles)

    def __hash__(self) -> int:
        return hash((self.shape, self.obstacles.tobytes()))

    def in_bounds(self, cell: tuple[int, int]) -> bool:
        r, c = cell
        return 0 <= r < self.height and 0 <= c < self.width

    def is_free(self, cell: tuple[int, int]) -> bool:
        return self.in_bounds(cell) and not self.obstacles[cell[0], cell[1]]

    def distance_from(self, cell: tuple[int, int]) -> np.ndarray:
        """Shortest 4-connected path length from every cell to ``cell`` (cached, read-only).

        Blocked and unreachable cells hold ``UNREACHABLE`` (-1).
        """
        key = (int(cell[0]), int(cell[1]))
        field = self._distance_cache.get(key)
        if field is None:
            field = distance_field(self.obstacles, key)
            field.flags.writeable = False
            self._distance_cache[key] = field
        return field

    def largest_component(self) -> np.ndarray:
        """Boolean mask of the largest 4-connected component of free cells."""
        return largest_component(self.obstacles)

    def to_rows(self, free: str = ".", blocked: str = "@") -> list[str]:
        return ["".join(blocked if b else free for b in row) for row in self.obstacles]

    @classmethod
    def from_rows(cls, rows: list[str] | str, name: str = "") -> GridMap:
        return cls(parse_rows(rows, source=name or "<rows>"), name=name)

    @classmethod
    def from_movingai(cls, path: str | Path) -> GridMap:
        path = Path(path)
        return cls(read_map(path), name=path.name)

    def save_movingai(self, path: str | Path) -> None:
        write_map(self.obstacles, path)

    @classmethod
    def random(
        cls, height: int, width: int, obstacle_density: float, rng: np.random.Generator
    ) -> GridMap:
        return cls(random_obstacles(height, width, obstacle_density, rng))

    @classmethod
    def maze(
        cls, height: int, width: int, wall_density: float, rng: np.random.Generator
    ) -> GridMap:
        return cls(maze_obstacles(height, width, wall_density, rng))

    @classmethod
    def warehouse(cls, height: int, width: int, **layout: int) -> GridMap:
        """:func:`warehouse_obstacles` (shelf_length, shelf_depth, margin)."""
        return cls(warehouse_obstacles(height, width, **layout), name=f"warehouse-{height}-{width}")


def parse_rows(rows: list[str] | str, source: str = "<rows>", first_line: int = 1) -> np.ndarray:
    """Parse ASCII rows (``.``, ``G``, ``S``, ``E`` free; ``@``, ``T``, ``#``, ``O``, ``W``
    blocked) into a map."""
    if isinstance(rows, str):
        rows = rows.strip("\n").splitlines()
    rows = [row.rstrip("\r") for row in rows]
    if not rows:
        raise MapFormatError(f"{source}: the map has no rows")
    width = len(rows[0])
    obstacles = np.zeros((len(rows), width), dtype=bool)
    for i, row in enumerate(rows):
        line = first_line + i
        if len(row) != width:
            raise MapFormatError(
                f"{source}:{line}: row has {len(row)} cells, expected {width} like the first row"
            )
        for j, char in enumerate(row):
            if char in BLOCKED_CHARS:
                obstacles[i, j] = True
            elif char not in FREE_CHARS:
                raise MapFormatError(
                    f"{source}:{line}: unknown map character {char!r} at column {j}"
                )
    return obstacles


def read_map(path: str | Path) -> np.ndarray:
    """Read a MovingAI ``.map`` file (``type``, ``height``, ``width``, ``map``, then the rows)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"map file not found: {path}")
    lines = path.read_text().splitlines()
    header: dict[str, str] = {}
    header_line: dict[str, int] = {}
    for index, line in enumerate(lines):
        words = line.split()
        if not words:
            continue
        if words[0] == "map":
            body_start = index + 1
            break
        if len(words) != 2 or words[0] not in ("type", "height", "width"):
            raise MapFormatError(f"{path}:{index + 1}: expected a header line, got {line!r}")
        header[words[0]] = words[1]
        header_line[words[0]] = index + 1
    else:
        raise MapFormatError(f"{path}:{len(lines)}: no 'map' line ending the header")
    for key in ("height", "width"):
        if key not in header:
            raise MapFormatError(f"{path}:{body_start}: header has no '{key}' line")
        if not header[key].isdigit() or int(header[key]) <= 0:
            raise MapFormatError(
                f"{path}:{header_line[key]}: '{key} {header[key]}' is not a positive integer"
            )
    height, width = int(header["height"]), int(header["width"])
    # Trailing blank lines are ignored; a blank line inside the body is a (ragged) row, so
    # that the line numbers of the messages stay those of the file.
    rows = lines[body_start:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != height:
        # Too many rows: point at the first extra one; too few: at the last line there is.
        line = body_start + min(len(rows), height) + (1 if len(rows) > height else 0)
        raise MapFormatError(
            f"{path}:{max(line, 1)}: header says height {height}, the file has {len(rows)} rows"
        )
    obstacles = parse_rows(rows, source=str(path), first_line=body_start + 1)
    if obstacles.shape[1] != width:
        raise MapFormatError(
            f"{path}:{body_start + 1}: header says width {width}, "
            f"the rows have {obstacles.shape[1]} cells"
        )
    return obstacles


def write_map(obstacles: np.ndarray, path: str | Path) -> None:
    """Write a MovingAI ``.map`` file (``@`` blocked, ``.`` free), atomically."""
    obstacles = np.asarray(obstacles, dtype=bool)
    height, width = obstacles.shape
    rows = ["".join("@" if b else "." for b in row) for row in obstacles]
    text = f"type octile\nheight {height}\nwidth {width}\nmap\n" + "\n".join(rows) + "\n"
    atomic_write_text(path, text)


def random_obstacles(
    height: int, width: int, obstacle_density: float, rng: np.random.Generator
) -> np.ndarray:
    """Each cell blocked independently with probability ``obstacle_density``."""
    if not 0.0 <= obstacle_density < 1.0:
        raise ValueError(f"obstacle_density must be in [0, 1), got {obstacle_density}")
    if height <= 0 or width <= 0:
        raise ValueError(f"map size must be positive, got {height}x{width}")
    return rng.random((height, width)) < obstacle_density


def warehouse_obstacles(
    height: int,
    width: int,
    shelf_length: int = 10,
    shelf_depth: int = 1,
    margin: int = 3,
) -> np.ndarray:
    """A warehouse floor: rows of shelves (``shelf_depth`` x ``shelf_length`` blocked cells)
    with aisles one cell wide between them and beside every shelf, inside a free ``margin``
    where stations would be (the Robot Runners' and RHCR's layouts). Deterministic; every
    shelf cell touches an aisle. 500 x 140 gives 42,000 free cells (60 %), about the Robot
    Runners' ``warehouse_large`` (38,586 of 70,000)."""
    if height <= 2 * margin or width <= 2 * margin:
        raise ValueError(f"a {height}x{width} warehouse has no room inside a margin of {margin}")
    if shelf_length < 1 or shelf_depth < 1:
        raise ValueError("shelves need a positive length and depth")
    obstacles = np.zeros((height, width), dtype=bool)
    rows = np.arange(margin, height - margin)
    cols = np.arange(margin, width - margin)
    shelf_row = (rows - margin) % (shelf_depth + 1) < shelf_depth
    shelf_col = (cols - margin) % (shelf_length + 1) < shelf_length
    # A shelf is cut where it would end against the margin's far edge without an aisle.
    shelf_row &= rows < height - margin - 1
    shelf_col &= cols < width - margin - 1
    obstacles[np.ix_(rows, cols)] = shelf_row[:, None] & shelf_col[None, :]
    return obstacles


MAZE_MAX_DENSITY = 0.75  # posts and connectors, the cells a wall can take, are 3/4 of a maze
MAZE_MAX_WALL_STEPS = 4  # a wall grows at most this many lattice steps (2 cells each)
MAZE_GO_STRAIGHT = 0.75  # the chance that a growing wall keeps its direction at each step


def maze_obstacles(
    height: int, width: int, wall_density: float, rng: np.random.Generator
) -> np.ndarray:
    """A maze with corridors one cell wide, like POGEMA's mazes (``../shared/pogema``).

    Walls one cell thick grow on a lattice: from a random post (odd row, odd column), in
    steps of two cells (connector, next post), up to ``MAZE_MAX_WALL_STEPS`` steps, turning
    at right angles with probability ``1 - MAZE_GO_STRAIGHT`` per step, until
    ``wall_density`` of the cells are blocked. Cells at (even row, even column) stay free,
    so corridors are one cell wide; walls may close a room off, which instance sampling
    handles by drawing from the largest free component.
    """
    if not 0.0 <= wall_density < MAZE_MAX_DENSITY:
        raise ValueError(
            f"a maze's wall density must be in [0, {MAZE_MAX_DENSITY}), got {wall_density}"
        )
    if height < 3 or width < 3:
        raise ValueError(f"a maze needs at least 3x3 cells, got {height}x{width}")
    obstacles = np.zeros((height, width), dtype=bool)
    target = int(round(wall_density * height * width))
    posts_r, posts_c = np.arange(1, height, 2), np.arange(1, width, 2)
    directions = np.array([(-1, 0), (1, 0), (0, -1), (0, 1)])
    # every attempt blocks at least its post unless it was blocked already; bound the loop
    for _ in range(50 * height * width):
        if obstacles.sum() >= target:
            break
        r, c = int(rng.choice(posts_r)), int(rng.choice(posts_c))
        dr, dc = directions[rng.integers(4)]
        obstacles[r, c] = True
        for _step in range(int(rng.integers(1, MAZE_MAX_WALL_STEPS + 1))):
            for k in (1, 2):  # the connector, then the next post
                if 0 <= r + k * dr < height and 0 <= c + k * dc < width:
                    obstacles[r + k * dr, c + k * dc] = True
            r, c = r + 2 * dr, c + 2 * dc
            if not (0 <= r < height and 0 <= c < width):
                break
            if rng.random() > MAZE_GO_STRAIGHT:
                dr, dc = (dc, dr) if rng.random() < 0.5 else (-dc, -dr)
    return obstacles


def _neighbours(cell: int, height: int, width: int):
    r, c = divmod(cell, width)
    if r > 0:
        yield cell - width
    if c > 0:
        yield cell - 1
    if r < height - 1:
        yield cell + width
    if c < width - 1:
        yield cell + 1


def distance_field(obstacles: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """BFS distances (4-connected) from ``source`` to every cell; -1 where unreachable."""
    height, width = obstacles.shape
    blocked = np.asarray(obstacles, dtype=bool).ravel().tolist()
    # Plain Python lists: element access on them is several times faster than on arrays.
    dist = [UNREACHABLE] * (height * width)
    r0, c0 = int(source[0]), int(source[1])
    if 0 <= r0 < height and 0 <= c0 < width and not blocked[r0 * width + c0]:
        start = r0 * width + c0
        dist[start] = 0
        frontier = [start]
        level = 0
        while frontier:
            level += 1
            nxt = []
            for cell in frontier:
                for n in _neighbours(cell, height, width):
                    if dist[n] < 0 and not blocked[n]:
                        dist[n] = level
                        nxt.append(n)
            frontier = nxt
    return np.array(dist, dtype=np.int32).reshape(height, width)


def component_labels(obstacles: np.ndarray) -> np.ndarray:
    """``H x W`` int32: each free cell's 4-connected component, numbered in row order of its
    first cell; ``-1`` on obstacles."""
    height, width = obstacles.shape
    blocked = np.asarray(obstacles, dtype=bool).ravel().tolist()
    label = [-1] * (height * width)
    current = 0
    for start in range(height * width):
        if blocked[start] or label[start] >= 0:
            continue
        label[start] = current
        stack = [start]
        while stack:
            cell = stack.pop()
            for n in _neighbours(cell, height, width):
                if label[n] < 0 and not blocked[n]:
                    label[n] = current
                    stack.append(n)
        current += 1
    return np.array(label, dtype=np.int32).reshape(height, width)


def largest_component(obstacles: np.ndarray) -> np.ndarray:
    """Mask of the largest 4-connected free component (ties: the first found in row order)."""
    labels = component_labels(obstacles)
    sizes = np.bincount(labels[labels >= 0].ravel())
    if sizes.size == 0:
        return np.zeros(labels.shape, dtype=bool)
    return labels == int(np.argmax(sizes))


# Action of a unit displacement (dr, dc), indexed by (dr + 1) * 3 + (dc + 1).
_ACTION_OF_DELTA = np.full(9, -1, dtype=np.int64)
_ACTION_OF_DELTA[(ACTIONS[:, 0] + 1) * 3 + ACTIONS[:, 1] + 1] = np.arange(len(ACTIONS))


def actions_between(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """The actions that move agents from ``before`` to ``after`` (any leading shape x 2)."""
    delta = np.asarray(after, dtype=np.int64) - np.asarray(before, dtype=np.int64)
    if np.abs(delta).sum(-1).max(initial=0) > 1:
        raise ValueError("positions differ by more than one move")
    return _ACTION_OF_DELTA[(delta[..., 0] + 1) * 3 + delta[..., 1] + 1]


def distance_fields(
    obstacles: np.ndarray, goals: np.ndarray, pad: int = 0, far: int = UNREACHABLE
) -> np.ndarray:
    """``B x N x (H + 2 pad) x (W + 2 pad)`` int32 BFS distances to each agent's goal.

    The same numbers as :func:`distance_field`, for all agents of all cases at once. Cells that
    are blocked, unreachable or in the ``pad``-wide border read ``far`` (default ``-1``); a
    border lets callers read windows or moves around any cell by plain indexing.

    Breadth-first over all fields together with a sparse frontier: each level only touches the
    cells it reaches, so the work is the number of free cells per field (not, as a dense wave
    is, that times the number of levels): what makes 1,000 agents on 200x200 affordable.
    """
    obstacles = np.asarray(obstacles, dtype=bool)
    goals = np.asarray(goals, dtype=np.int64)
    batch, num_agents = goals.shape[:2]
    height, width = obstacles.shape[1:]
    border = max(int(pad), 1)  # at least one blocked ring: neighbours need no bounds checks
    rows, cols = height + 2 * border, width + 2 * border
    cells = rows * cols
    free = np.zeros((batch, rows, cols), dtype=bool)
    free[:, border : border + height, border : border + width] = ~obstacles
    free = free.ravel()
    steps = np.array([-cols, -1, 1, cols], dtype=np.int64)
    dist = np.full(batch * num_agents * cells, UNREACHABLE, dtype=np.int32)
    # The frontier as (field, cell) pairs: field f = b * N + i, dist index f * cells + cell,
    # and free index b * cells + cell (map_base[f]); no division in the loop.
    fields = np.arange(batch * num_agents, dtype=np.int64)
    map_base = (fields // num_agents) * cells
    goal_cell = ((goals[..., 0] + border) * cols + goals[..., 1] + border).reshape(-1)
    on_map = ((goals >= 0) & (goals < (height, width))).all(-1).reshape(-1)
    start = on_map & free[map_base + np.where(on_map, goal_cell, 0)]
    field, cell = fields[start], goal_cell[start]
    level = 0
    while field.size:
        dist[field * cells + cell] = level
        level += 1
        field = np.repeat(field, 4)
        cell = (cell[:, None] + steps).ravel()
        open_cell = free[map_base[field] + cell]
        field, cell = field[open_cell], cell[open_cell]
        index = field * cells + cell
        fresh = dist[index] == UNREACHABLE
        field, cell, index = field[fresh], cell[fresh], index[fresh]
        # Several frontier cells reach the same new cell: let each write its own code into it
        # and keep the one whose write stuck (the next level's first line overwrites it).
        codes = -2 - np.arange(index.size, dtype=np.int32)
        dist[index] = codes
        first = dist[index] == codes
        field, cell = field[first], cell[first]
    dist = dist.reshape(batch, num_agents, rows, cols)
    if far != UNREACHABLE:
        dist[dist == UNREACHABLE] = far
    if border != pad:
        dist = dist[..., border - pad : rows - border + pad, border - pad : cols - border + pad]
    return np.ascontiguousarray(dist)


def padded_distance_fields(obstacles: np.ndarray, goals: np.ndarray, far: int) -> np.ndarray:
    """:func:`distance_fields` with a one-cell border, ``B x N x (H+2) x (W+2)``: blocked,
    unreachable and off-map cells read ``far``, so the five moves of any free cell are plain
    lookups at ``position + ACTIONS + 1``."""
    return distance_fields(obstacles, goals, pad=1, far=far)


def shortest_path_lengths(
    obstacles: np.ndarray, starts: np.ndarray, goals: np.ndarray
) -> np.ndarray:
    """``N`` BFS distances from each agent's start to its goal on one ``H x W`` map, ignoring
    the other agents (``-1``: unreachable); their sum is the flowtime's lower bound."""
    starts = np.asarray(starts, dtype=np.int64)
    fields = distance_fields(np.asarray(obstacles)[None], np.asarray(goals)[None])[0]
    return fields[np.arange(len(starts)), starts[:, 0], starts[:, 1]].astype(np.int64)


def valid_targets(obstacles: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """``B x N x 5`` bool: which actions stay on the map and off obstacles."""
    height, width = obstacles.shape[1:]
    target = positions[..., None, :] + ACTIONS  # B x N x 5 x 2
    rows, cols = target[..., 0], target[..., 1]
    on_map = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
    case = np.arange(positions.shape[0])[:, None, None]
    return on_map & ~obstacles[case, rows.clip(0, height - 1), cols.clip(0, width - 1)]
