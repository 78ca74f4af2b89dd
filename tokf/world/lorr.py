"""The League of Robot Runners' files: problems in, outputs out, and a referee that replays them.

A **problem** (the competition's JSON: ``mapFile``, ``agentFile``, ``taskFile``, ``teamSize``,
``numTasksReveal``, ``taskAssignmentStrategy``; paths relative to the JSON) is read by
:func:`read_problem` into a :class:`LorrProblem`: the map (MovingAI's format; ``E`` emitters and
``S`` service points are free), the robots' start cells and the task pool. Agent and task
files give a count on their first line, then one linear cell index ``row * width + col`` a
line. Every problem is checked as it is read, and an error names the file and the line.

The tasks are dealt as the 2023 simulator deals them (``roundrobin``): robot ``k`` of ``n``
gets pool line ``(j * n + k) mod m`` as its ``j``-th task, the step after it stood on the last
one (:meth:`tokf.world.lifelong.TaskStream.round_robin`); task ids count the assignments in
the order they are made (the first ``n`` at step 0, in robot order).

An **output** (:func:`output_document`) is the competition's own format, so that the start
kit's evaluation mode or any referee can replay it: ``actionModel``, ``AllValid``,
``teamSize``, ``start`` (``[row, col, "E"]``), ``numTaskFinished``, ``sumOfCost``,
``makespan``, ``actualPaths`` and ``plannerPaths`` (``"F,R,C,W,..."``; ``T`` where the planner
ran over its time), ``plannerTimes``, ``errors``, ``events`` (per robot ``[task id, step,
"assigned" | "finished"]``) and ``tasks`` (``[task id, row, col]``). Four-connected runs, which
the competition has no model for, write ``actionModel: "MAPF"`` with the moves ``U``, ``L``,
``D``, ``R`` and ``W``. :func:`replay_output` re-simulates an output from its problem alone and
counts the tasks finished.

Plain NumPy and the standard library.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tokf.world.grid import IDLE, read_map
from tokf.world.instance import InvalidInstanceError
from tokf.world.turning import (
    MOVE_HEADINGS,
    TURNING_ACTION_NAMES,
    WAIT,
    invalid_robots,
    turning_step,
)

STRATEGIES = ("roundrobin",)
PROBLEM_KEYS = ("mapFile", "agentFile", "taskFile", "teamSize")
MOVE_LETTERS = ("U", "L", "D", "R", "W")  # four-connected: the world's moves, then wait
ACTION_MODEL_NAMES = {"turning": "MAPF_T", "four_connected": "MAPF"}


@dataclass(eq=False)
class LorrProblem:
    """One competition problem: ``starts`` ``N x 2`` and the task ``pool`` ``M x 2`` are
    ``(row, col)`` cells of ``obstacles`` (``H x W``, True blocked)."""

    name: str
    path: str
    map_file: str
    obstacles: np.ndarray
    starts: np.ndarray
    pool: np.ndarray
    num_tasks_reveal: int = 1
    strategy: str = "roundrobin"

    @property
    def team_size(self) -> int:
        return len(self.starts)

    @property
    def map_name(self) -> str:
        return Path(self.map_file).stem


def read_cells(path: str | Path, kind: str, obstacles: np.ndarray) -> np.ndarray:
    """An agent or task file's cells, ``K x 2`` ``(row, col)``: a count, then one linear index
    a line, each on the map and free (errors name the file and the line)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{kind} file not found: {path}")
    lines = path.read_text().split("\n")
    height, width = obstacles.shape
    try:
        count = int(lines[0])
    except ValueError:
        raise InvalidInstanceError(
            f"{path}:1: expected the number of {kind}s, got {lines[0]!r}"
        ) from None
    body = lines[1 : 1 + count]
    if len(body) < count or (body and not body[-1].strip()):
        found = sum(1 for line in body if line.strip())
        raise InvalidInstanceError(f"{path}:1: says {count} {kind}s, the file has {found}")
    try:
        cells = np.array([int(line) for line in body], dtype=np.int64)
    except ValueError:
        for number, line in enumerate(body, start=2):
            if not line.strip().lstrip("-").isdigit():
                raise InvalidInstanceError(
                    f"{path}:{number}: expected a cell index, got {line!r}"
                ) from None
        raise
    off = np.flatnonzero((cells < 0) | (cells >= height * width))
    if len(off):
        raise InvalidInstanceError(
            f"{path}:{off[0] + 2}: cell {cells[off[0]]} is off the {height}x{width} map"
        )
    rows, cols = np.divmod(cells, width)
    blocked = np.flatnonzero(obstacles[rows, cols])
    if len(blocked):
        line = blocked[0]
        raise InvalidInstanceError(
            f"{path}:{line + 2}: {kind} cell {cells[line]} (row {rows[line]}, col {cols[line]}) "
            "is on an obstacle"
        )
    return np.stack([rows, cols], -1)


def read_problem(path: str | Path) -> LorrProblem:
    """Read and check one competition problem JSON (module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"problem file not found: {path}")
    try:
        spec = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise InvalidInstanceError(f"{path}:{error.lineno}: not JSON: {error.msg}") from None
    if not isinstance(spec, dict):
        raise InvalidInstanceError(f"{path}: expected a JSON object")
    missing = [key for key in PROBLEM_KEYS if key not in spec]
    if missing:
        raise InvalidInstanceError(f"{path}: the problem has no {missing}")
    strategy = spec.get("taskAssignmentStrategy", "roundrobin")
    if strategy not in STRATEGIES:
        raise InvalidInstanceError(
            f"{path}: taskAssignmentStrategy {strategy!r} is not one tokf deals ({STRATEGIES})"
        )
    reveal = spec.get("numTasksReveal", 1)
    team_size = spec["teamSize"]
    for key, value in (("teamSize", team_size), ("numTasksReveal", reveal)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise InvalidInstanceError(f"{path}: {key} must be a positive integer, got {value!r}")
    map_file = path.parent / spec["mapFile"]
    obstacles = read_map(map_file)
    starts = read_cells(path.parent / spec["agentFile"], "agent", obstacles)
    if len(starts) < team_size:
        raise InvalidInstanceError(
            f"{path.parent / spec['agentFile']}: teamSize is {team_size}, "
            f"the file has {len(starts)} starts"
        )
    starts = starts[:team_size]
    cells = starts[:, 0] * obstacles.shape[1] + starts[:, 1]
    _, first, counts = np.unique(cells, return_index=True, return_counts=True)
    if (counts > 1).any():
        cell = cells[first[np.argmax(counts > 1)]]
        robots = np.flatnonzero(cells == cell)[:2]
        raise InvalidInstanceError(
            f"{path.parent / spec['agentFile']}:{robots[1] + 2}: robots {robots[0]} and "
            f"{robots[1]} share the start cell {cell}"
        )
    pool = read_cells(path.parent / spec["taskFile"], "task", obstacles)
    if len(pool) == 0:
        raise InvalidInstanceError(f"{path.parent / spec['taskFile']}: no tasks")
    return LorrProblem(
        path.stem, str(path), str(map_file), obstacles, starts, pool, reveal, strategy
    )


def action_letters(action_model: str) -> tuple[str, ...]:
    """The letters an output writes for each action code of the action model."""
    return TURNING_ACTION_NAMES if action_model == "turning" else MOVE_LETTERS


def _paths(actions: np.ndarray, letters: tuple[str, ...], late: np.ndarray | None = None):
    """One ``"F,R,W,..."`` string a robot from ``T x N`` action codes (``T`` on late steps)."""
    table = np.array(list(letters) + ["T"])
    codes = np.asarray(actions, dtype=np.int64)
    if late is not None:
        codes = np.where(late[:, None], len(letters), codes)
    return [",".join(row) for row in table[codes.T].tolist()]


def output_document(
    problem: LorrProblem,
    action_model: str,
    executed: np.ndarray,
    planned: np.ndarray,
    late: np.ndarray,
    planner_times: list[float],
    events: list[list[list]],
    tasks: list[list[int]],
    errors: list[list],
) -> dict:
    """The competition's output of one run (module docstring): ``executed`` and ``planned``
    ``T x N`` action codes, ``late`` ``T`` bool (the planner ran over its time)."""
    steps = len(executed)
    finished = sum(1 for robot in events for event in robot if event[2] == "finished")
    return {
        "actionModel": ACTION_MODEL_NAMES[action_model],
        "AllValid": "Yes" if not errors else "No",
        "teamSize": problem.team_size,
        "start": [[row, col, "E"] for row, col in problem.starts.tolist()],
        "numTaskFinished": finished,
        "sumOfCost": problem.team_size * steps,  # every robot holds a task at every step
        "makespan": steps,
        "actualPaths": _paths(executed, action_letters(action_model)),
        "plannerPaths": _paths(planned, action_letters(action_model), late),
        "plannerTimes": [round(seconds, 6) for seconds in planner_times],
        "errors": errors,
        "events": events,
        "tasks": tasks,
    }


def joint_as_turning(
    action_model: str, orientations: np.ndarray, actions: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A joint action as turning ``(orientations, actions)``: a four-connected move is a step
    forward facing its way, staying a wait (so one rule checks both models)."""
    if action_model == "turning":
        return orientations, actions
    staying = actions == IDLE
    return np.where(staying, 0, MOVE_HEADINGS[np.where(staying, 0, actions)]), np.where(
        staying, WAIT, 0
    )


def replay_output(problem: LorrProblem, output: dict | str | Path) -> dict:
    """Re-simulate an output's ``actualPaths`` from the problem's starts (all facing east) under
    its action model, dealing the tasks round robin afresh: ``{"steps", "errands",
    "invalid_steps"}``; every step is checked against the rules (an invalid one counts, and
    every robot waits, as the competition's simulator does)."""
    if not isinstance(output, dict):
        output = json.loads(Path(output).read_text())
    model = {name: model for model, name in ACTION_MODEL_NAMES.items()}.get(output["actionModel"])
    if model is None:
        raise InvalidInstanceError(f"output: unknown actionModel {output['actionModel']!r}")
    letters = {letter: code for code, letter in enumerate(action_letters(model))}
    paths = [path.split(",") if path else [] for path in output["actualPaths"]]
    if len(paths) != problem.team_size:
        raise InvalidInstanceError(
            f"output: {len(paths)} paths for the problem's {problem.team_size} robots"
        )
    steps = len(paths[0]) if paths else 0
    if any(len(path) != steps for path in paths):
        raise InvalidInstanceError("output: the robots' paths differ in length")
    try:
        actions = np.array([[letters[a] for a in path] for path in paths], dtype=np.int64).T
    except KeyError as error:
        raise InvalidInstanceError(f"output: unknown action {error.args[0]!r}") from None
    positions = problem.starts.copy()
    orientations = np.zeros(problem.team_size, dtype=np.int64)
    num, size = problem.team_size, len(problem.pool)
    assigned = np.zeros(num, dtype=np.int64)  # tasks each robot was given so far, minus one
    errands = invalid = 0
    for step in range(steps):
        facing, turning_actions = joint_as_turning(model, orientations, actions[step])
        if invalid_robots(problem.obstacles, positions, facing, turning_actions).any():
            invalid += 1
            continue
        positions, facing = turning_step(positions, facing, turning_actions)
        if model == "turning":
            orientations = facing
        goal = problem.pool[(assigned * num + np.arange(num)) % size]
        done = (positions == goal).all(-1)
        errands += int(done.sum())
        assigned += done
    return {"steps": steps, "errands": errands, "invalid_steps": invalid}


def random_problem(
    obstacles: np.ndarray, team_size: int, num_tasks: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Distinct start cells and a task pool drawn uniformly from the largest free component of
    a floor, as the competition's generator draws them: ``(starts, pool)``, ``(row, col)``
    cells. For choosing settings on task streams other than the benchmark's own."""
    from tokf.world.grid import largest_component

    cells = np.argwhere(largest_component(np.asarray(obstacles, dtype=bool)))
    if team_size > len(cells):
        raise InvalidInstanceError(
            f"random_problem: {team_size} robots for {len(cells)} cells of the largest component"
        )
    starts = cells[rng.choice(len(cells), team_size, replace=False)]
    return starts, cells[rng.integers(len(cells), size=num_tasks)]


def write_problem(
    folder: str | Path,
    name: str,
    map_file: str | Path,
    width: int,
    starts: np.ndarray,
    pool: np.ndarray,
) -> Path:
    """Write a problem in the competition's format: ``<name>.json`` beside ``<name>.agents``
    and ``<name>.tasks`` in ``folder``, naming ``map_file`` (relative to ``folder`` where it
    can be); returns the JSON's path."""
    import os

    from tokf.io import atomic_write_text

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for suffix, cells in (("agents", starts), ("tasks", pool)):
        linear = np.asarray(cells)[:, 0] * width + np.asarray(cells)[:, 1]
        text = f"{len(linear)}\n" + "".join(f"{cell}\n" for cell in linear.tolist())
        atomic_write_text(folder / f"{name}.{suffix}", text)
    spec = {
        "mapFile": os.path.relpath(Path(map_file).resolve(), folder.resolve()),
        "agentFile": f"{name}.agents",
        "teamSize": len(starts),
        "taskFile": f"{name}.tasks",
        "numTasksReveal": 1,
        "taskAssignmentStrategy": "roundrobin",
    }
    path = folder / f"{name}.json"
    atomic_write_text(path, json.dumps(spec, indent=4) + "\n")
    return path
