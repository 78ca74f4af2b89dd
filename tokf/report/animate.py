"""Animated GIFs of one rollout, so that a failure can be understood at a glance.

A frame shows the map (obstacles dark), every agent as a coloured disc with its index and its
goal as a hollow square of the same colour, and the communication graph (SPEC §2) as faint grey
lines. One *focus* agent (by default the first that is not on its goal at the end) is ringed,
with its communication radius dashed and its neighbours' edges coloured by the TOKF split
(SPEC §3): green when the neighbour lies in its *towards* half-plane, ``(p_j - p_i) . (g_i - p_i)
>= 0``, orange when it lies behind; the dashed line through the agent is that half-plane's
boundary. Agents standing on their goal are drawn lighter.

:func:`animate_rollout` draws one line of an evaluation's ``rollouts.jsonl``;
:func:`animate_from_eval` reads an evaluation folder and picks the most instructive case.
"""

from __future__ import annotations

import csv
import json
import logging
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle

from tokf.io import atomic_path
from tokf.world import communication_graph, pad_paths
from tokf.world.lifelong import goal_timeline

log = logging.getLogger(__name__)

TOWARDS_COLOUR = "#2ca02c"  # green: the neighbour lies in the half-plane facing the goal
BACKWARDS_COLOUR = "#ff7f0e"  # orange: it lies behind
EDGE_COLOUR = "#9a9a9a"
OBSTACLE_COLOUR = "#3a3a3a"
FREE_COLOUR = "#f7f7f2"
FOCUS_COLOUR = "#d62728"
FIGSIZE_IN = 5.0
DPI = 80
HOLD_S = 1.5
REQUIRED_KEYS = ("map_rows", "starts", "goals", "paths")


def side_colour(towards: bool) -> str:
    """The colour of a neighbour's edge: green towards the focus agent's goal, orange behind."""
    return TOWARDS_COLOUR if towards else BACKWARDS_COLOUR


def focus_edge_colours(
    positions: np.ndarray, goals: np.ndarray, focus: int, comm_radius: float = 7.0
) -> dict[int, str]:
    """For one step, each neighbour ``j`` of agent ``focus`` and the colour of its edge.

    The side comes from :func:`tokf.world.communication_graph`'s ``towards`` flags for the
    edges ``j -> focus`` (the messages ``focus`` receives), so the picture shows exactly the
    split the TOKF layer applies.
    """
    graph = communication_graph(np.asarray(positions)[None], np.asarray(goals)[None], comm_radius)
    incoming = graph.edge_index[1] == focus
    return {
        int(j): side_colour(bool(t))
        for j, t in zip(graph.edge_index[0, incoming], graph.towards[incoming])
    }


def parse_record(record: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``obstacles`` (H x W bool), ``starts``, ``goals`` (N x 2) and positions (T x N x 2)."""
    missing = [key for key in REQUIRED_KEYS if key not in record]
    if missing:
        raise ValueError(f"rollout record lacks {', '.join(missing)}")
    rows = record["map_rows"]
    if not rows or len({len(row) for row in rows}) != 1:
        raise ValueError("rollout record: map_rows must be non-empty rows of equal length")
    obstacles = np.array([[ch != "." for ch in row] for row in rows], dtype=bool)
    starts = np.asarray(record["starts"], dtype=np.int64).reshape(-1, 2)
    if is_lifelong(record):
        goals = np.array([given[0][1:] for given in record["goals"]], dtype=np.int64).reshape(-1, 2)
    else:
        goals = np.asarray(record["goals"], dtype=np.int64).reshape(-1, 2)
    paths = record["paths"]
    if not (len(starts) == len(goals) == len(paths)) or not paths:
        raise ValueError(
            f"rollout record: {len(starts)} starts, {len(goals)} goals and {len(paths)} paths"
        )
    if any(len(path) == 0 for path in paths):
        raise ValueError("rollout record: an agent's path is empty")
    positions = pad_paths([np.asarray(path, dtype=np.int64) for path in paths])
    return obstacles, starts, goals, positions


def is_lifelong(record: dict) -> bool:
    """A lifelong rollout's record: each robot's goals as ``[t, row, col]`` rows, the step
    each was given (``tokf-evaluate mode=lifelong``)."""
    goals = record.get("goals") or [[]]
    return bool(goals[0]) and isinstance(goals[0][0], list)


def goals_over_time(record: dict, steps: int) -> np.ndarray:
    """``T x N x 2``: every robot's goal at every step of the record (one-shot: its one goal)."""
    if not is_lifelong(record):
        goals = np.asarray(record["goals"], dtype=np.int64).reshape(-1, 2)
        return np.broadcast_to(goals, (steps, *goals.shape)).copy()
    return goal_timeline(record["goals"], steps)


def default_focus(positions: np.ndarray, goals: np.ndarray) -> int:
    """The first agent not on its goal at the end (the one a failure is about), else 0."""
    away = np.flatnonzero((positions[-1] != goals).any(axis=-1))
    return int(away[0]) if len(away) else 0


def _flag(value: object) -> bool:
    """A boolean from a results row: real bools, or the strings csv gives back."""
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "yes")
    return bool(value)


def verdict(result: dict) -> str:
    """``SUCCESS``, ``FAILED (deadlock)`` or ``FAILED (time limit)`` from a results row; a
    lifelong row's throughput (goals reached per step)."""
    if "throughput" in result and "success" not in result:
        return f"throughput {float(result['throughput']):.3f}"
    if _flag(result.get("success")):
        return "SUCCESS"
    return "FAILED (deadlock)" if _flag(result.get("deadlock")) else "FAILED (time limit)"


def _agent_colours(num_agents: int) -> np.ndarray:
    # tab10/tab20 are the most distinguishable; beyond 20 agents only hue can tell them apart.
    if num_agents <= 10:
        cmap, values = colormaps["tab10"], np.arange(num_agents)
    elif num_agents <= 20:
        cmap, values = colormaps["tab20"], np.arange(num_agents)
    else:
        cmap, values = colormaps["gist_rainbow"], np.linspace(0, 1, num_agents, endpoint=False)
    return np.array([to_rgb(cmap(v)) for v in values])


def _half_disc(centre: np.ndarray, to_goal: np.ndarray, radius: float) -> np.ndarray:
    """Polygon (x = col, y = row) of the half of the comm disc facing the goal."""
    u = to_goal / np.linalg.norm(to_goal)
    v = np.array([-u[1], u[0]])
    phi = np.linspace(0.0, np.pi, 33)[:, None]
    rowcol = centre + radius * (np.cos(phi) * v + np.sin(phi) * u)
    return rowcol[:, ::-1]


def animate_rollout(
    record: dict,
    out_file: str | Path,
    comm_radius: float = 7.0,
    focus_agent: int | None = None,
    fps: int = 4,
    result: dict | None = None,
    title: str = "",
    goal_lines: bool = True,
    hold_s: float = HOLD_S,
) -> Path:
    """Draw one rollout record (a line of ``rollouts.jsonl``) as an animated GIF at ``out_file``.

    One frame per time step ``t = 0..T``, then the last frame held ``hold_s`` seconds (as
    ``round(hold_s * fps)`` repeated frames; Pillow stores repeated frames as one longer frame).
    ``result`` (the case's ``results.csv`` row) adds SUCCESS / FAILED to the final frames.
    The file is written under a temporary name and renamed, so it is either whole or absent.
    """
    obstacles, _, goals, positions = parse_record(record)
    height, width = obstacles.shape
    steps, num_agents = positions.shape[:2]
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    timeline = goals_over_time(record, steps)  # T x N x 2
    lifelong = is_lifelong(record)
    if focus_agent is None and lifelong:  # the robot that reached the fewest goals
        focus = int(np.argmin(record.get("goals_reached") or [0]))
    elif focus_agent is None:
        focus = default_focus(positions, goals)
    else:
        focus = int(focus_agent)
    if not 0 <= focus < num_agents:
        raise ValueError(f"focus_agent {focus} is not an agent of this case (0..{num_agents - 1})")
    case_id = str(record.get("case_id", ""))
    hold = max(int(round(hold_s * fps)), 0)
    end_text = verdict(result) if result is not None else ""
    colours = _agent_colours(num_agents)
    light = 0.45 * colours + 0.55  # on goal: the agent's colour washed towards white
    on_goal = (positions == timeline).all(axis=-1)  # T x N
    # Goals reached by step t (lifelong: a robot on its goal gets the next one at once).
    reached = np.cumsum(np.concatenate([[0], (timeline[1:] != timeline[:-1]).any(-1).sum(1)]))

    # A Figure with its own Agg canvas (not pyplot): no global backend switch, nothing left
    # open in a notebook or a long-running process that imports this module.
    fig = Figure(figsize=(FIGSIZE_IN, FIGSIZE_IN), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.06, 0.17, 0.91, 0.74))
    ax.imshow(
        obstacles,
        cmap=_two_colour_map(),
        vmin=0,
        vmax=1,
        extent=(-0.5, width - 0.5, height - 0.5, -0.5),
        interpolation="nearest",
    )
    ax.set_xlim(-0.5, width - 0.5)
    ax.set_ylim(height - 0.5, -0.5)  # row 0 at the top, as a .map file reads
    tick = 5 if max(height, width) <= 40 else 10
    ax.set_xticks(range(0, width, tick))
    ax.set_yticks(range(0, height, tick))
    ax.tick_params(labelsize=6, length=2, pad=1)
    grid = [[(c - 0.5, -0.5), (c - 0.5, height - 0.5)] for c in range(1, width)]
    grid += [[(-0.5, r - 0.5), (width - 0.5, r - 0.5)] for r in range(1, height)]
    ax.add_collection(LineCollection(grid, colors="#dddddd", linewidths=0.3, zorder=1))

    cell_pt = 72 * FIGSIZE_IN * 0.74 / max(height, width)  # a cell's side in points
    label_pt = float(np.clip(0.42 * cell_pt, 3.0, 9.0))
    goal_boxes = []
    for agent, (gr, gc) in enumerate(goals):
        box = ax.add_patch(
            Rectangle(
                (gc - 0.42, gr - 0.42),
                0.84,
                0.84,
                fill=False,
                edgecolor=colours[agent],
                linewidth=1.4,
                zorder=2,
            )
        )
        goal_boxes.append(box)

    legend = fig.legend(
        handles=_legend_handles(),
        loc="lower center",
        ncol=3,
        fontsize=6,
        frameon=False,
        handlelength=1.8,
        columnspacing=1.0,
    )
    _freeze_background(fig, ax, legend)

    # Artists created once and updated per frame: far cheaper than redrawing the axes.
    goal_segments = LineCollection([], linewidths=0.6, alpha=0.45, zorder=2)
    comm_edges = LineCollection([], colors=EDGE_COLOUR, linewidths=0.6, alpha=0.6, zorder=3)
    focus_edges = LineCollection([], linewidths=2.0, zorder=4)
    towards_area = Polygon(
        np.zeros((3, 2)), closed=True, facecolor=TOWARDS_COLOUR, alpha=0.08, zorder=1.5
    )
    boundary = Line2D([], [], color="#333333", linestyle="--", linewidth=0.9, zorder=4)
    radius_circle = Circle(
        (0, 0), comm_radius, fill=False, edgecolor="#555555", linestyle="--", lw=0.9, zorder=4
    )
    trail = Line2D([], [], color=colours[focus], linewidth=1.0, alpha=0.7, zorder=4.5)
    ring = Circle((0, 0), 0.62, fill=False, edgecolor=FOCUS_COLOUR, linewidth=2.0, zorder=6)
    for artist in (goal_segments, comm_edges, focus_edges):
        ax.add_collection(artist)
    for patch in (towards_area, radius_circle, ring):
        ax.add_patch(patch)
    ax.add_line(boundary)
    ax.add_line(trail)
    discs = [
        ax.add_patch(Circle((0, 0), 0.4, linewidth=0.6, edgecolor="black", zorder=5))
        for _ in range(num_agents)
    ]
    labels = [
        ax.text(
            0,
            0,
            str(agent),
            ha="center",
            va="center",
            fontsize=label_pt * (0.8 if agent >= 10 else 1.0),
            fontweight="bold",
            zorder=7,
        )
        for agent in range(num_agents)
    ]
    # The verdict banner goes in the half of the map away from the focus agent's final cell,
    # so that it never hides the place the failure is about.
    banner_y = 0.1 if positions[-1, focus, 0] < height / 2 else 0.9
    banner = ax.text(
        0.5,
        banner_y,
        "",
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=12,
        fontweight="bold",
        color="white",
        zorder=10,
        bbox={"boxstyle": "round", "facecolor": "black", "alpha": 0.0, "linewidth": 0},
    )
    heading = ax.set_title("", fontsize=8, pad=4)

    def draw(t: int, final: bool) -> None:
        here, goals = positions[t], timeline[t]
        if lifelong:
            for agent, box in enumerate(goal_boxes):
                box.set_xy((goals[agent, 1] - 0.42, goals[agent, 0] - 0.42))
        xy = here[:, ::-1].astype(float)  # (row, col) -> (x = col, y = row)
        for agent in range(num_agents):
            home = bool(on_goal[t, agent])
            discs[agent].set_center(xy[agent])
            discs[agent].set_facecolor(light[agent] if home else colours[agent])
            discs[agent].set_edgecolor(colours[agent] if home else "black")
            labels[agent].set_position(xy[agent])
            labels[agent].set_color("black" if home else "white")
        away = np.flatnonzero(~on_goal[t])
        goal_segments.set_segments([[xy[a], goals[a, ::-1]] for a in away] if goal_lines else [])
        goal_segments.set_color(colours[away])

        graph = communication_graph(here[None], goals[None], comm_radius)
        source, target = graph.edge_index
        pairs = (source < target) & (source != focus) & (target != focus)  # each link once
        comm_edges.set_segments([[xy[s], xy[d]] for s, d in zip(source[pairs], target[pairs])])
        sides = focus_edge_colours(here, goals, focus, comm_radius)
        focus_edges.set_segments([[xy[focus], xy[j]] for j in sides])
        focus_edges.set_color(list(sides.values()))

        centre = here[focus].astype(float)
        ring.set_center(xy[focus])
        radius_circle.set_center(xy[focus])
        trail.set_data(positions[: t + 1, focus, 1], positions[: t + 1, focus, 0])
        to_goal = (goals[focus] - here[focus]).astype(float)
        if to_goal.any():
            # The boundary is perpendicular to agent -> goal; it spans the comm disc.
            across = np.array([-to_goal[1], to_goal[0]]) / np.linalg.norm(to_goal)
            ends = np.stack([centre - comm_radius * across, centre + comm_radius * across])
            boundary.set_data(ends[:, 1], ends[:, 0])
            towards_area.set_xy(_half_disc(centre, to_goal, comm_radius))
            towards_area.set_visible(True)
        else:  # on its goal: no direction, every neighbour counts as towards (SPEC §3)
            boundary.set_data([], [])
            towards_area.set_visible(False)

        if lifelong:
            status = f"step {t}/{steps - 1}   goals reached {int(reached[t])}"
        else:
            status = f"step {t}/{steps - 1}   on goal {int(on_goal[t].sum())}/{num_agents}"
        status += f"   focus: agent {focus}"
        if final and end_text:
            status += f"   {end_text}"
        first_line = "  ".join(part for part in (title, case_id) if part)
        heading.set_text(f"{first_line}\n{status}" if first_line else status)
        if final and end_text:
            banner.set_text(end_text)
            banner.get_bbox_patch().set_facecolor(
                FOCUS_COLOUR if end_text.startswith("FAILED") else TOWARDS_COLOUR
            )
            banner.get_bbox_patch().set_alpha(0.8)

    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    writer = PillowWriter(fps=fps)
    # The temporary keeps the .gif suffix, which Pillow picks the format by. setup/finish by
    # hand, not writer.saving(): that context calls finish() even after an error, which then
    # fails on the missing frames and hides the error that mattered.
    with atomic_path(out_file) as tmp:
        writer.setup(fig, str(tmp), dpi=DPI)
        for t in range(steps):
            draw(t, final=t == steps - 1)
            writer.grab_frame()
        for _ in range(hold):  # Pillow stores these as one frame held hold/fps seconds
            writer.grab_frame()
        writer.finish()
    log.info(
        "%s: %d steps, focus agent %d -> %s (%.0f kB)",
        case_id or "rollout",
        steps,
        focus,
        out_file,
        out_file.stat().st_size / 1024,
    )
    return out_file


def _freeze_background(fig: Figure, ax, legend) -> None:
    """Render what never changes (map, grid, goals, ticks, legend) once into a bitmap.

    Every frame is otherwise a full redraw, and the legend's and ticks' text dominate its
    cost; the bitmap, drawn under the moving artists, makes a frame about twice as fast.
    """
    fig.canvas.draw()
    background = np.asarray(fig.canvas.buffer_rgba()).copy()
    legend.remove()
    for artist in [*ax.images, *ax.collections, *ax.patches]:
        artist.remove()
    ax.set_axis_off()  # ticks and spines are in the bitmap; the title still draws
    ax.patch.set_visible(False)
    fig.patch.set_visible(False)
    fig.figimage(background, origin="upper", zorder=-1)


def _two_colour_map() -> ListedColormap:
    return ListedColormap([FREE_COLOUR, OBSTACLE_COLOUR])


def _legend_handles() -> list[Line2D]:
    def disc(face: str, edge: str = "black") -> dict:
        return {"marker": "o", "markersize": 6, "markerfacecolor": face, "markeredgecolor": edge}

    blue = "#1f77b4"
    return [
        Line2D([], [], linestyle="", label="agent (index)", **disc(blue)),
        Line2D([], [], linestyle="", label="on its goal", **disc("#a3c4dc", blue)),
        Line2D(
            [],
            [],
            linestyle="",
            marker="s",
            markersize=6,
            markerfacecolor="none",
            markeredgecolor=blue,
            label="goal",
        ),
        Line2D([], [], color=EDGE_COLOUR, linewidth=0.8, label="comm link"),
        Line2D([], [], color=TOWARDS_COLOUR, linewidth=2, label="focus: neighbour towards goal"),
        Line2D([], [], color=BACKWARDS_COLOUR, linewidth=2, label="focus: neighbour behind"),
        Line2D(
            [],
            [],
            linestyle="",
            marker="o",
            markersize=8,
            markerfacecolor="none",
            markeredgecolor=FOCUS_COLOUR,
            markeredgewidth=1.5,
            label="focus agent",
        ),
        Line2D([], [], color="#555555", linestyle="--", linewidth=0.9, label="comm radius"),
        Line2D([], [], color="#333333", linestyle="--", linewidth=0.9, label="half-plane boundary"),
    ]


def read_rollout_lines(rollouts_file: Path) -> list[dict]:
    """The records of a ``rollouts.jsonl``, a line each; a line that is not JSON, or a file
    with none, is an error naming it."""
    records = []
    with rollouts_file.open() as lines:
        for number, line in enumerate(lines, start=1):
            if line.strip():
                try:
                    records.append(json.loads(line))
                except json.JSONDecodeError as error:
                    raise ValueError(f"{rollouts_file}:{number}: not JSON ({error})") from None
    if not records:
        raise ValueError(f"{rollouts_file}: no rollouts in it")
    return records


def read_eval(eval_dir: str | Path) -> tuple[list[dict], dict[str, dict]]:
    """An evaluation folder's rollout records, and its ``results.csv`` rows by case id."""
    eval_dir = Path(eval_dir)
    if not eval_dir.is_dir():
        raise FileNotFoundError(f"{eval_dir}: no such evaluation folder")
    rollouts_file, results_file = eval_dir / "rollouts.jsonl", eval_dir / "results.csv"
    for needed in (rollouts_file, results_file):
        if not needed.is_file():
            raise FileNotFoundError(
                f"{needed}: missing (an evaluation folder holds what tokf-evaluate writes)"
            )
    records = read_rollout_lines(rollouts_file)
    with results_file.open(newline="") as table:
        results = {row["case_id"]: row for row in csv.DictReader(table) if "case_id" in row}
    return records, results


def _failed(record: dict, result: dict | None) -> bool:
    if result is not None:
        return not _flag(result.get("success"))
    _, _, goals, positions = parse_record(record)  # no row: judge by the final positions
    return bool((positions[-1] != goals).any())


def choose_case(records: list[dict], results: dict[str, dict], case: str | int | None) -> int:
    """The index of the record to draw.

    ``case``: a case id, or an index into ``rollouts.jsonl`` (an int, or a string of digits
    that is not a case id); ``None``: the most instructive case, the first failure (a
    deadlock first), else the longest successful rollout; lifelong rollouts: the one whose
    robots reached the fewest goals each.
    """
    ids = [str(record.get("case_id", "")) for record in records]
    if case is None and all(is_lifelong(record) for record in records):
        # Lifelong: nothing fails; the case whose robots reached the fewest goals per robot.
        return int(np.argmin([np.mean(rec.get("goals_reached") or [0]) for rec in records]))
    if case is None:
        rows = [results.get(case_id) for case_id in ids]
        failed = [i for i, (rec, row) in enumerate(zip(records, rows)) if _failed(rec, row)]
        deadlocked = [i for i in failed if rows[i] is not None and _flag(rows[i].get("deadlock"))]
        if deadlocked or failed:
            return (deadlocked or failed)[0]
        return int(np.argmax([max(len(path) for path in rec["paths"]) for rec in records]))
    if isinstance(case, str) and case in ids:
        return ids.index(case)
    if isinstance(case, str) and not case.strip().lstrip("-").isdigit():
        shown = ", ".join(ids[:5]) + (", ..." if len(ids) > 5 else "")
        raise ValueError(f"unknown case id {case!r}; this evaluation has {shown}")
    index = int(case)
    if not -len(records) <= index < len(records):
        raise ValueError(f"case index {index} out of range: the evaluation has {len(records)}")
    return index % len(records)


def animate_from_eval(
    eval_dir: str | Path,
    out_file: str | Path,
    case: str | int | None = None,
    **kwargs,
) -> Path:
    """Animate one case of an evaluation folder (``tokf-evaluate``'s ``out_dir``).

    ``case`` as in :func:`choose_case`; the case's ``results.csv`` row gives the verdict shown
    at the end. ``kwargs`` go to :func:`animate_rollout`.
    """
    records, results = read_eval(eval_dir)
    index = choose_case(records, results, case)
    record = records[index]
    result = results.get(str(record.get("case_id", "")))
    log.info(
        "%s: drawing case %s (index %d)%s",
        eval_dir,
        record.get("case_id", "?"),
        index,
        f", {verdict(result)}" if result is not None else "",
    )
    return animate_rollout(record, out_file, result=result, **kwargs)
