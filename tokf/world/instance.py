"""MAPF instances: a map, the agents' starts and goals; MovingAI ``.scen`` I/O and validation."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tokf.io import atomic_write_text
from tokf.world.grid import UNREACHABLE, GridMap, component_labels


class InvalidInstanceError(ValueError):
    """An instance that breaks the rules of the world (SPEC §1) or a malformed scenario file."""


@dataclass(eq=False)
class Instance:
    """A map with ``N`` agents: ``starts`` and ``goals`` are ``N x 2`` int arrays of ``(row, col)``.

    Construction validates: every start and goal free and on the map, starts pairwise distinct,
    goals pairwise distinct, every goal reachable from its start.
    """

    grid: GridMap
    starts: np.ndarray
    goals: np.ndarray
    name: str = ""
    map_file: str = ""
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.starts = np.asarray(self.starts, dtype=np.int64).reshape(-1, 2)
        self.goals = np.asarray(self.goals, dtype=np.int64).reshape(-1, 2)
        validate(self.grid, self.starts, self.goals, source=self.name or "instance")

    @property
    def num_agents(self) -> int:
        return len(self.starts)

    def lower_bounds(self) -> np.ndarray:
        """Each agent's shortest-path length, ignoring the others (a lower bound of its cost)."""
        return np.array(
            [self.grid.distance_from(tuple(g))[tuple(s)] for s, g in zip(self.starts, self.goals)],
            dtype=np.int64,
        )

    def first(self, num_agents: int) -> Instance:
        """The same instance restricted to its first ``num_agents`` agents."""
        if num_agents > self.num_agents:
            raise InvalidInstanceError(
                f"{self.name or 'instance'}: asked for {num_agents} agents, "
                f"it has {self.num_agents}"
            )
        return Instance(
            self.grid,
            self.starts[:num_agents],
            self.goals[:num_agents],
            self.name,
            self.map_file,
            dict(self.metadata),
        )


def validate(
    grid: GridMap, starts: np.ndarray, goals: np.ndarray, source: str = "instance"
) -> None:
    """Raise :class:`InvalidInstanceError` naming the first problem found, if any."""
    if starts.shape != goals.shape:
        raise InvalidInstanceError(f"{source}: {len(starts)} starts but {len(goals)} goals")
    if len(starts) == 0:
        raise InvalidInstanceError(f"{source}: an instance needs at least one agent")
    for kind, cells in (("start", starts), ("goal", goals)):
        for agent, (r, c) in enumerate(cells.tolist()):
            if not grid.in_bounds((r, c)):
                raise InvalidInstanceError(
                    f"{source}: agent {agent}'s {kind} (row {r}, col {c}) is off the "
                    f"{grid.height}x{grid.width} map"
                )
            if grid.obstacles[r, c]:
                raise InvalidInstanceError(
                    f"{source}: agent {agent}'s {kind} (row {r}, col {c}) is on an obstacle"
                )
        seen: dict[tuple[int, int], int] = {}
        for agent, cell in enumerate(map(tuple, cells.tolist())):
            if cell in seen:
                raise InvalidInstanceError(
                    f"{source}: agents {seen[cell]} and {agent} share the {kind} "
                    f"(row {cell[0]}, col {cell[1]})"
                )
            seen[cell] = agent
    for agent, (start, goal) in enumerate(zip(starts.tolist(), goals.tolist())):
        if grid.distance_from(tuple(goal))[start[0], start[1]] == UNREACHABLE:
            raise InvalidInstanceError(
                f"{source}: agent {agent}'s goal (row {goal[0]}, col {goal[1]}) is unreachable "
                f"from its start (row {start[0]}, col {start[1]})"
            )


def sample_instance(
    grid: GridMap, num_agents: int, rng: np.random.Generator, name: str = ""
) -> Instance:
    """Distinct starts and distinct goals drawn uniformly from the largest free component."""
    cells = np.argwhere(grid.largest_component())
    if len(cells) < num_agents:
        raise InvalidInstanceError(
            f"{name or 'map'}: its largest free component has {len(cells)} cells, "
            f"too few for {num_agents} agents"
        )
    starts = cells[rng.choice(len(cells), num_agents, replace=False)]
    goals = cells[rng.choice(len(cells), num_agents, replace=False)]
    return Instance(grid, starts, goals, name=name)


def read_scen(
    scen_path: str | Path, num_agents: int | None = None, map_path: str | Path | None = None
) -> Instance:
    """Read the first ``num_agents`` agents (all when None) of a MovingAI ``.scen`` file.

    The map is ``map_path`` or, by default, the file the scenario names, beside the scenario.
    """
    grid, starts, goals, map_path = read_scen_lines(scen_path, num_agents, map_path)
    return Instance(grid, starts, goals, name=Path(scen_path).stem, map_file=str(map_path))


def read_scen_lines(
    scen_path: str | Path, num_agents: int | None = None, map_path: str | Path | None = None
) -> tuple[GridMap, np.ndarray, np.ndarray, Path]:
    """A ``.scen`` file's map and the starts and goals of its first ``num_agents`` lines (all
    when None), ``(grid, starts, goals, map_path)``, read but not checked against the map: a
    one-shot instance checks them as an :class:`Instance`, a lifelong task stream (where
    cells repeat) with :func:`check_task_stream`."""
    scen_path = Path(scen_path)
    if not scen_path.is_file():
        raise FileNotFoundError(f"scenario file not found: {scen_path}")
    lines = scen_path.read_text().splitlines()
    if not lines or not lines[0].strip().startswith("version"):
        raise InvalidInstanceError(f"{scen_path}:1: expected 'version 1', got {lines[:1]!r}")
    starts, goals, map_names, map_size = [], [], set(), None
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        if num_agents is not None and len(starts) == num_agents:
            break
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 9:
            raise InvalidInstanceError(
                f"{scen_path}:{number}: expected 9 tab-separated fields "
                f"(bucket map W H start_x start_y goal_x goal_y optimal_length), got {len(fields)}"
            )
        try:
            width, height, sx, sy, gx, gy = (int(f) for f in fields[2:8])
            float(fields[8])
        except ValueError as error:
            raise InvalidInstanceError(f"{scen_path}:{number}: {error}") from None
        map_names.add(fields[1])
        map_size = (height, width)
        # MovingAI's x is the column and y the row.
        starts.append((sy, sx))
        goals.append((gy, gx))
    if not starts:
        raise InvalidInstanceError(f"{scen_path}: no agents in the scenario")
    if num_agents is not None and len(starts) < num_agents:
        raise InvalidInstanceError(
            f"{scen_path}: asked for {num_agents} agents, the scenario has only {len(starts)}"
        )
    if len(map_names) > 1:
        raise InvalidInstanceError(f"{scen_path}: the lines name several maps: {sorted(map_names)}")
    if map_path is None:
        map_path = scen_path.parent / Path(map_names.pop()).name
    grid = GridMap.from_movingai(map_path)
    if map_size != grid.shape:
        raise InvalidInstanceError(
            f"{scen_path}: scenario says the map is {map_size[0]}x{map_size[1]} (HxW), "
            f"{map_path} is {grid.height}x{grid.width}"
        )
    return grid, np.array(starts), np.array(goals), Path(map_path)


def check_task_stream(
    grid: GridMap, starts: np.ndarray, goals: np.ndarray, source: str = "tasks"
) -> None:
    """Raise :class:`InvalidInstanceError` naming the first problem of a lifelong task stream:
    ``starts`` (``N x 2``) free, on the map and pairwise distinct; every goal (``M x 2``, cells
    may repeat: a stream comes back to its stations) free, on the map and reachable from the
    start of the robot it is dealt to (goal ``j`` goes to robot ``j mod N``). ``goals[j]`` is
    line ``j + 2`` of a ``.scen`` file (its header is line 1)."""
    for kind, cells in (("start", starts), ("goal", goals)):
        rows, cols = np.asarray(cells, dtype=np.int64).reshape(-1, 2).T
        off = (rows < 0) | (rows >= grid.height) | (cols < 0) | (cols >= grid.width)
        bad = off.copy()
        bad[~off] = grid.obstacles[rows[~off], cols[~off]]
        if bad.any():
            line = int(np.argmax(bad))
            where = "off the map" if off[line] else "on an obstacle"
            raise InvalidInstanceError(
                f"{source}:{line + 2}: the {kind} (row {rows[line]}, col {cols[line]}) is {where}"
            )
    seen: dict[tuple[int, int], int] = {}
    for agent, cell in enumerate(map(tuple, np.asarray(starts).tolist())):
        if cell in seen:
            raise InvalidInstanceError(
                f"{source}:{agent + 2}: robots {seen[cell]} and {agent} share the start "
                f"(row {cell[0]}, col {cell[1]})"
            )
        seen[cell] = agent
    starts, goals = np.asarray(starts).reshape(-1, 2), np.asarray(goals).reshape(-1, 2)
    labels = component_labels(grid.obstacles)
    robot = np.arange(len(goals)) % len(starts)
    apart = labels[goals[:, 0], goals[:, 1]] != labels[starts[robot, 0], starts[robot, 1]]
    if apart.any():
        line = int(np.argmax(apart))
        raise InvalidInstanceError(
            f"{source}:{line + 2}: robot {robot[line]}'s goal (row {goals[line, 0]}, col "
            f"{goals[line, 1]}) is unreachable from its start"
        )


def write_scen(instance: Instance, path: str | Path, map_name: str) -> None:
    """Write ``instance`` as a MovingAI ``.scen`` (bucket 0; optimal_length = BFS distance)."""
    lower = instance.lower_bounds()
    lines = ["version 1"]
    for (sr, sc), (gr, gc), length in zip(instance.starts.tolist(), instance.goals.tolist(), lower):
        lines.append(
            f"0\t{map_name}\t{instance.grid.width}\t{instance.grid.height}"
            f"\t{sc}\t{sr}\t{gc}\t{gr}\t{float(length):.8f}"
        )
    atomic_write_text(path, "\n".join(lines) + "\n")
