"""``tokf-view``: a run's replay as one self-contained HTML page, for any browser, offline.

The page (script and style inline, no network, no server) plays one rollout of a run folder's
``rollouts.jsonl``: one-shot and lifelong, four-connected and turning robots (their heading
drawn), from ``tokf-evaluate``, the POGEMA and MovingAI suites and the League of Robot Runners
suite (records with ``actions`` strings instead of ``paths``). Play, pause, step, scrub, speed,
zoom and pan; a click on a robot follows it: its path, its goal and, lifelong, its next goals,
the robots within the communication radius (SPEC §2) split as the TOKF layer splits them
(SPEC §3: neighbour ``j`` of robot ``i`` is *towards* when ``(p_j - p_i) . (g_i - p_i) >= 0``,
else *behind*; a robot on its goal has every neighbour towards). Robots are coloured by state
(:data:`STATE_COLOURS`): on its goal (lifelong: reaching one at this step), moving (it moved or
turned into this step), waiting, stuck (still for ``stuck_steps`` steps or more).

The encoding is compact so that 10,000 robots over 5,000 steps fit (``python -m tokf.bench
view``): the start cells, then every step's move of every robot as one byte (:func:`encode_moves`:
the world's move codes 0..3 up, left, down, right, 4 stay, 5 and 6 turns clockwise and
counter-clockwise), each goal a robot is given as (step, cell), the goals reached by each step;
each array deflated and base64-encoded in one JSON block (:func:`page_payload`). The page
inflates them (the browser's ``DecompressionStream``), keeps every robot's state every
:data:`KEYFRAME_EVERY` steps so that a seek replays at most that many steps, draws the static
map once into an offscreen bitmap and the robots in one pass per colour. It exposes its state as
``window.tokfView`` (``ready``, ``step``, ``numSteps``, ``positions()``, ``orientations()``,
``goals()``, ``stateNames()``, ``goalsReached()``, ``play()``, ``pause()``, ``stepForward()``,
``stepBack()``, ``seek(t)``, ``follow(i)``, ``neighbours()``, ``cellToPixel(r, c)``,
``setView(scale, x, y)``, ``render()``, ``measure(seconds, speed)``) for tests and the
benchmark.

:func:`view_run` is the command; :func:`replay_from_record` reads one record of any producer;
:func:`write_view` writes a :class:`Replay`; :func:`read_payload` and :func:`decode_moves` read a
page back as the page itself would (the tests' round trip).
"""

from __future__ import annotations

import base64
import csv
import json
import logging
import re
import zlib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from tokf.io import atomic_write_text
from tokf.report.animate import choose_case, is_lifelong, parse_record, read_rollout_lines
from tokf.world.grid import ACTIONS, IDLE
from tokf.world.turning import HEADING_MOVES, MOVE_HEADINGS, TURNING_ACTION_NAMES

log = logging.getLogger(__name__)

TEMPLATE = "view_template.html"
DATA_MARK = "__TOKF_VIEW_DATA__"
KEYFRAME_EVERY = 64
DEFAULT_COMM_RADIUS = 7.0  # SPEC §2
DEFAULT_STUCK_STEPS = 5
STAY, CLOCKWISE, COUNTER = IDLE, 5, 6  # move codes beside the world's four moves 0..3
STATES = ("goal", "moving", "waiting", "stuck")
STATE_COLOURS = {  # deterministic: the browser test reads them back from screenshots
    "goal": "#2ca02c",
    "moving": "#1f77b4",
    "waiting": "#f2b701",
    "stuck": "#d62728",
}
COLOURS = {
    **STATE_COLOURS,
    "free": "#f7f7f2",
    "obstacle": "#3a3a3a",
    "background": "#ffffff",
    "grid": "#e2e2da",
    "focus": "#7b2cbf",
    "towards": "#2ca02c",
    "behind": "#ff7f0e",
    "heading": "#111111",
}
LORR_LETTERS = {"turning": TURNING_ACTION_NAMES, "four_connected": ("U", "L", "D", "R", "W")}


@dataclass(eq=False)
class Replay:
    """One rollout as the page draws it.

    ``obstacles`` ``H x W`` (True blocked); ``starts`` ``N x 2`` ``(row, col)`` cells;
    ``moves`` ``(T - 1) x N`` uint8 move codes (:func:`encode_moves`), so ``T`` steps
    ``0 .. T - 1``; ``goals[i]`` robot ``i``'s goals, ``K x 3`` rows ``(t, row, col)``, the step
    each was given (one-shot: one row at ``t = 0``); ``reached`` ``T``: goals reached by each
    step (lifelong: cumulated; one-shot: robots on their goal at that step). ``orientations0``:
    turning robots' headings at step 0 (0 east, 1 south, 2 west, 3 north), else None.
    """

    case_id: str
    obstacles: np.ndarray
    starts: np.ndarray
    moves: np.ndarray
    goals: list[np.ndarray]
    reached: np.ndarray
    lifelong: bool
    orientations0: np.ndarray | None = None
    comm_radius: float = DEFAULT_COMM_RADIUS
    title: str = ""
    info: dict = field(default_factory=dict)

    @property
    def turning(self) -> bool:
        return self.orientations0 is not None

    @property
    def num_steps(self) -> int:
        return len(self.moves) + 1

    @property
    def num_robots(self) -> int:
        return len(self.starts)


# --- moves: encode, decode -----------------------------------------------------------------

_CODE_OF_DELTA = np.full(9, 255, dtype=np.uint8)
_CODE_OF_DELTA[(ACTIONS[:, 0] + 1) * 3 + ACTIONS[:, 1] + 1] = np.arange(len(ACTIONS))


def encode_moves(positions: np.ndarray, orientations: np.ndarray | None = None) -> np.ndarray:
    """``(T - 1) x N`` uint8 move codes from ``T x N x 2`` positions (and, for turning robots,
    ``T x N`` orientations): 0..3 the world's moves, 4 stay, 5 / 6 a turn clockwise / counter.

    A step that is neither (a jump, a turn by 180°, a move that does not face its way) is a
    ValueError naming the robot and the step."""
    positions = np.asarray(positions, dtype=np.int64)
    delta = positions[1:] - positions[:-1]
    bad = (np.abs(delta) > 1).any(-1)
    index = np.clip(delta[..., 0] + 1, 0, 2) * 3 + np.clip(delta[..., 1] + 1, 0, 2)
    codes = _CODE_OF_DELTA[index]
    bad |= codes == 255
    if orientations is not None:
        orientations = np.asarray(orientations, dtype=np.int64)
        turn = (orientations[1:] - orientations[:-1]) % 4
        moved = codes != STAY
        bad |= moved & (MOVE_HEADINGS[np.where(moved, codes, 0)] != orientations[1:])
        bad |= ~moved & (turn == 2)
        codes = np.where(~moved & (turn == 1), CLOCKWISE, codes)
        codes = np.where(~moved & (turn == 3), COUNTER, codes).astype(np.uint8)
    if bad.any():
        step, robot = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(
            f"robot {robot} from step {step} to {step + 1}: "
            f"{positions[step, robot].tolist()} -> {positions[step + 1, robot].tolist()} "
            "is not one move of the action model"
        )
    return codes.astype(np.uint8)


def decode_moves(
    starts: np.ndarray, moves: np.ndarray, orientations0: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """``T x N x 2`` positions (and ``T x N`` orientations for turning robots) from the start
    cells and the move codes: what the page reconstructs."""
    moves = np.asarray(moves, dtype=np.int64)
    step = np.concatenate([ACTIONS, np.zeros((2, 2), dtype=np.int64)])[moves]
    positions = np.concatenate([np.asarray(starts, dtype=np.int64)[None], step]).cumsum(0)
    if orientations0 is None:
        return positions, None
    orientations = np.empty((len(moves) + 1, len(starts)), dtype=np.int64)
    orientations[0] = orientations0
    for t, codes in enumerate(moves):
        now = orientations[t]
        now = np.where(codes < STAY, MOVE_HEADINGS[np.minimum(codes, 3)], now)
        orientations[t + 1] = (now + (codes == CLOCKWISE) - (codes == COUNTER)) % 4
    return positions, orientations


def turning_moves_of_actions(actions: np.ndarray, orientations0: np.ndarray) -> np.ndarray:
    """Move codes from LoRR's turning actions (``T x N``: 0 forward, 1 clockwise, 2 counter,
    3 wait; :mod:`tokf.world.turning`): forward becomes the move the robot faces."""
    actions = np.asarray(actions, dtype=np.int64)
    codes = np.empty(actions.shape, dtype=np.uint8)
    facing = np.asarray(orientations0, dtype=np.int64).copy()
    for t, row in enumerate(actions):
        codes[t] = np.select(
            [row == 0, row == 1, row == 2], [HEADING_MOVES[facing], CLOCKWISE, COUNTER], STAY
        )
        facing = (facing + (row == 1) - (row == 2)) % 4
    return codes


def states_at(replay: Replay, step: int, stuck_steps: int = DEFAULT_STUCK_STEPS) -> list[str]:
    """Every robot's state at ``step`` (:data:`STATES`), by the page's rule: ``goal`` on its goal
    (lifelong: also given its next goal at this step, so reaching one), else ``moving`` if it
    moved or turned into this step, ``stuck`` if still for ``stuck_steps`` steps or more,
    else ``waiting``."""
    positions, _ = decode_moves(replay.starts, replay.moves[:step], replay.orientations0)
    here = positions[step]
    last = np.zeros(replay.num_robots, dtype=np.int64)  # the step each last moved into
    if step > 0:
        moved = replay.moves[:step] != STAY  # moved[k]: from step k into step k + 1
        last = np.where(moved.any(0), step - np.argmax(moved[::-1], axis=0), 0)
    states = []
    for robot, rows in enumerate(replay.goals):
        rows = np.asarray(rows).reshape(-1, 3)
        current = int(np.flatnonzero(rows[:, 0] <= step)[-1]) if (rows[:, 0] <= step).any() else 0
        reached_now = replay.lifelong and step > 0 and current > 0 and rows[current, 0] == step
        if (here[robot] == rows[current, 1:]).all() or reached_now:
            states.append("goal")
        elif step > 0 and last[robot] == step:
            states.append("moving")
        elif step - last[robot] >= stuck_steps:
            states.append("stuck")
        else:
            states.append("waiting")
    return states


# --- records of every producer --------------------------------------------------------------


def _reached_by_step(goals: list[np.ndarray], steps: int) -> np.ndarray:
    """Lifelong: goals reached by each step (a goal given at ``t > 0`` is one reached at t)."""
    given = np.concatenate([np.asarray(g, dtype=np.int64).reshape(-1, 3)[:, 0] for g in goals])
    given = np.clip(given[given > 0], 0, steps - 1)
    return np.cumsum(np.bincount(given, minlength=steps))[:steps]


def _resolve(path: str, base: Path) -> Path:
    """``path`` as written (relative to where the run was made), else relative to ``base``."""
    candidate = Path(path)
    if candidate.exists() or candidate.is_absolute():
        return candidate
    return base / candidate if (base / candidate).exists() else candidate


def _lorr_replay(record: dict, base: Path, comm_radius: float) -> Replay:
    """A League of Robot Runners record (:mod:`tokf.suites.lorr`): ``starts``, ``actions`` as
    one ``"F,R,C,W,..."`` string a robot, ``events`` (``[task id, step, "assigned" |
    "finished"]``); the map and the task pool from the record's ``problem``, dealt round robin
    (robot ``k`` of ``n``'s ``j``-th task is pool line ``(j n + k) mod m``)."""
    from tokf.world.lorr import read_problem

    problem_file = _resolve(str(record.get("problem", "")), base)
    if not problem_file.is_file():
        raise FileNotFoundError(
            f"{problem_file}: the LoRR record's problem file is missing (it names the map and "
            "the tasks; run tokf-view from the folder the run was made in)"
        )
    problem = read_problem(problem_file)
    model = record.get("action_model", "turning")
    if model not in LORR_LETTERS:
        raise ValueError(f"LoRR record: unknown action_model {model!r}")
    table = np.full(256, 255, dtype=np.uint8)  # a letter's byte -> its action code
    for code, letter in enumerate(LORR_LETTERS[model]):
        table[ord(letter)] = code
    strings = record["actions"]
    starts = np.asarray(record["starts"], dtype=np.int64).reshape(-1, 2)
    if len(strings) != len(starts):
        raise ValueError(f"LoRR record: {len(strings)} action strings for {len(starts)} robots")
    rows = [table[np.frombuffer(s.replace(",", "").encode(), dtype=np.uint8)] for s in strings]
    if len({len(row) for row in rows}) > 1:
        raise ValueError("LoRR record: the robots' action strings differ in length")
    actions = np.stack(rows).T if rows else np.zeros((0, 0), dtype=np.uint8)
    if (actions == 255).any():
        robot = int(np.argwhere(actions == 255)[0, 1])
        raise ValueError(f"LoRR record: robot {robot}'s actions have a letter not of {model}")
    num, size = len(starts), len(problem.pool)
    goals = []
    for robot, events in enumerate(record.get("events") or [[[0, 0, "assigned"]]] * num):
        times = [int(step) for _, step, kind in events if kind == "assigned"]
        cells = problem.pool[(np.arange(len(times)) * num + robot) % size]
        goals.append(np.column_stack([times, cells]).astype(np.int64))
    orientations0 = np.zeros(num, dtype=np.int64) if model == "turning" else None  # all east
    if model == "turning":
        moves = turning_moves_of_actions(actions, orientations0)
    else:
        moves = actions.astype(np.uint8)  # U L D R W: the world's moves, then stay
    steps = len(moves) + 1
    return Replay(
        case_id=str(record.get("case_id", "")),
        obstacles=problem.obstacles,
        starts=starts,
        moves=moves,
        goals=goals,
        reached=_reached_by_step(goals, steps),
        lifelong=True,
        orientations0=orientations0,
        comm_radius=comm_radius,
        info={"map": problem.map_name, "action_model": model},
    )


def replay_from_record(
    record: dict, base: str | Path = ".", comm_radius: float = DEFAULT_COMM_RADIUS
) -> Replay:
    """One line of any producer's ``rollouts.jsonl`` as a :class:`Replay`.

    ``tokf-evaluate`` (one-shot and lifelong), the POGEMA and MovingAI suites: ``map_rows``,
    ``starts``, ``goals``, ``paths``; the LoRR suite: ``actions`` and ``events`` (its files
    looked up as written, else under ``base``)."""
    if "actions" in record and "paths" not in record:
        return _lorr_replay(record, Path(base), comm_radius)
    obstacles, starts, _, positions = parse_record(record)
    steps = len(positions)
    lifelong = is_lifelong(record)
    if lifelong:
        goals = [np.asarray(given, dtype=np.int64).reshape(-1, 3) for given in record["goals"]]
        reached = _reached_by_step(goals, steps)
    else:
        cells = np.asarray(record["goals"], dtype=np.int64).reshape(-1, 2)
        goals = [np.array([[0, r, c]], dtype=np.int64) for r, c in cells.tolist()]
        reached = (positions == cells).all(-1).sum(1)
    return Replay(
        case_id=str(record.get("case_id", "")),
        obstacles=obstacles,
        starts=positions[0],
        moves=encode_moves(positions),
        goals=goals,
        reached=reached,
        lifelong=lifelong,
        comm_radius=comm_radius,
        info={"map": Path(str(record.get("map_file") or "")).stem},
    )


# --- the page ------------------------------------------------------------------------------


def _pack(array: np.ndarray, dtype: str) -> str:
    raw = np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()
    return base64.b64encode(zlib.compress(raw, 6)).decode("ascii")


def _unpack(text: str, dtype: str) -> np.ndarray:
    return np.frombuffer(zlib.decompress(base64.b64decode(text)), np.dtype(dtype).newbyteorder("<"))


def page_payload(replay: Replay, stuck_steps: int = DEFAULT_STUCK_STEPS) -> dict:
    """The page's data: sizes and settings, and each array deflated and base64-encoded."""
    height, width = replay.obstacles.shape
    if max(height, width) > np.iinfo(np.uint16).max:
        raise ValueError(f"a {height}x{width} map is too large for the page (65,535 at most)")
    if stuck_steps < 1:
        raise ValueError(f"stuck_steps must be at least 1, got {stuck_steps}")
    steps, num = replay.num_steps, replay.num_robots
    if replay.moves.shape != (steps - 1, num):
        raise ValueError(f"moves are {replay.moves.shape}, expected {(steps - 1, num)}")
    if len(replay.goals) != num or any(len(g) == 0 for g in replay.goals):
        raise ValueError("every robot needs at least one goal")
    goals = [np.asarray(g, dtype=np.int64).reshape(-1, 3) for g in replay.goals]
    offsets = np.concatenate([[0], np.cumsum([len(g) for g in goals])])
    flat = np.concatenate(goals)
    orientations0 = replay.orientations0 if replay.turning else np.zeros(num)
    return {
        "version": 1,
        "title": replay.title,
        "caseId": replay.case_id,
        "info": replay.info,
        "height": height,
        "width": width,
        "numRobots": num,
        "numSteps": steps,
        "lifelong": replay.lifelong,
        "turning": replay.turning,
        "commRadius": float(replay.comm_radius),
        "stuckSteps": int(stuck_steps),
        "keyframeEvery": KEYFRAME_EVERY,
        "states": list(STATES),
        "colours": COLOURS,
        "map": _pack(replay.obstacles.reshape(-1), "u1"),
        "startRows": _pack(replay.starts[:, 0], "u2"),
        "startCols": _pack(replay.starts[:, 1], "u2"),
        "orientations0": _pack(orientations0, "u1"),
        "moves": _pack(replay.moves.reshape(-1), "u1"),
        "goalOffsets": _pack(offsets, "u4"),
        "goalSteps": _pack(flat[:, 0], "u4"),
        "goalCells": _pack(flat[:, 1] * width + flat[:, 2], "u4"),
        "reached": _pack(np.asarray(replay.reached), "u4"),
    }


def render_page(payload: dict) -> str:
    """The HTML page of a payload: the template with the data in its JSON block."""
    template = resources.files("tokf.report").joinpath(TEMPLATE).read_text(encoding="utf-8")
    data = json.dumps(payload, separators=(",", ":")).replace("<", "\\u003c")  # no "</script"
    return template.replace(DATA_MARK, data, 1)


def write_view(
    replay: Replay, out_file: str | Path, stuck_steps: int = DEFAULT_STUCK_STEPS
) -> Path:
    """Write ``replay``'s page to ``out_file`` (atomically) and return its path."""
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_file, render_page(page_payload(replay, stuck_steps)))
    size = out_file.stat().st_size
    log.info(
        "%s: %d robots, %d steps%s -> %s (%s)",
        replay.case_id or "rollout",
        replay.num_robots,
        replay.num_steps,
        ", turning" if replay.turning else "",
        out_file,
        f"{size / 1e6:.1f} MB" if size >= 1e6 else f"{size / 1e3:.0f} kB",
    )
    return out_file


def read_payload(page: str | Path) -> dict:
    """A page's payload with its arrays decoded (numpy), as the page reads them: the inverse of
    :func:`page_payload` (``moves`` reshaped to ``(T - 1) x N``, ``starts`` ``N x 2``,
    ``goals`` a ``K x 3`` array a robot)."""
    text = Path(page).read_text(encoding="utf-8")
    found = re.search(r'<script id="tokf-data" type="application/json">(.*?)</script>', text, re.S)
    if found is None:
        raise ValueError(f"{page}: not a tokf-view page")
    payload = json.loads(found.group(1))
    width, num, steps = payload["width"], payload["numRobots"], payload["numSteps"]
    offsets = _unpack(payload["goalOffsets"], "u4").astype(np.int64)
    times = _unpack(payload["goalSteps"], "u4").astype(np.int64)
    cells = _unpack(payload["goalCells"], "u4").astype(np.int64)
    flat = np.column_stack([times, cells // width, cells % width])
    decoded = {
        "obstacles": _unpack(payload["map"], "u1").reshape(payload["height"], width).astype(bool),
        "starts": np.column_stack(
            [_unpack(payload["startRows"], "u2"), _unpack(payload["startCols"], "u2")]
        ).astype(np.int64),
        "orientations0": _unpack(payload["orientations0"], "u1").astype(np.int64),
        "moves": _unpack(payload["moves"], "u1").reshape(steps - 1, num),
        "goals": [flat[offsets[i] : offsets[i + 1]] for i in range(num)],
        "reached": _unpack(payload["reached"], "u4").astype(np.int64),
    }
    return {**payload, **decoded}


# --- a run folder --------------------------------------------------------------------------


def read_rollouts(run_dir: str | Path) -> tuple[list[dict], dict[str, dict], dict]:
    """A run folder's rollout records, its ``results.csv`` rows by case id (if it has one) and
    its ``summary.json`` (if any)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"{run_dir}: no such run folder")
    rollouts = run_dir / "rollouts.jsonl"
    if not rollouts.is_file():
        raise FileNotFoundError(
            f"{rollouts}: missing (a run folder holds what tokf-evaluate or a suite writes)"
        )
    records = read_rollout_lines(rollouts)
    results: dict[str, dict] = {}
    if (run_dir / "results.csv").is_file():
        with (run_dir / "results.csv").open(newline="") as table:
            for row in csv.DictReader(table):
                key = row.get("case_id") or row.get("instance")
                if key:
                    results[key] = row
    summary = {}
    if (run_dir / "summary.json").is_file():
        summary = json.loads((run_dir / "summary.json").read_text())
    return records, results, summary


def _short(value: object) -> str:
    """A results cell for the page's header: numbers with at most 3 decimals."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    return str(int(number)) if number.is_integer() else f"{number:.3f}"


def _comm_radius(summary: dict) -> float | None:
    for where in (summary, summary.get("identity") or {}, summary.get("world") or {}):
        if isinstance(where, dict) and where.get("comm_radius") is not None:
            return float(where["comm_radius"])
    return None


def view_run(
    run_dir: str | Path,
    out_file: str | Path | None = None,
    case: str | int | None = None,
    comm_radius: float | None = None,
    stuck_steps: int = DEFAULT_STUCK_STEPS,
) -> Path:
    """Write the page of one case of a run folder; returns its path (default
    ``RUN_DIR/view.html``).

    ``case``: a case id or an index into ``rollouts.jsonl``; None: as ``tokf-animate`` picks
    (the first failure; lifelong: the case whose robots reached the fewest goals; LoRR: the
    first instance). ``comm_radius``: None takes the run's own where its summary says, else
    SPEC §2's 7."""
    run_dir = Path(run_dir)
    records, results, summary = read_rollouts(run_dir)
    if case is None and all("paths" not in record for record in records):
        index = 0
    else:
        index = choose_case(records, results, case)
    record = records[index]
    radius = comm_radius if comm_radius is not None else _comm_radius(summary)
    replay = replay_from_record(record, run_dir, DEFAULT_COMM_RADIUS if radius is None else radius)
    policy = summary.get("policy") or (summary.get("identity") or {}).get("policy")
    replay.title = " · ".join(str(part) for part in (run_dir.name, replay.case_id) if part)
    if policy:
        replay.info["policy"] = str(policy)
    result = results.get(replay.case_id)
    if result:
        for key in ("success", "throughput", "errands", "flowtime", "makespan"):
            value = result.get(key)
            if value not in (None, ""):
                replay.info[key] = _short(value)
    log.info("%s: case %s (index %d of %d)", run_dir, replay.case_id, index, len(records))
    return write_view(replay, out_file or run_dir / "view.html", stuck_steps)
