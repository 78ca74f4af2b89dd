"""The report's figures: one style per method, panels of a handful of series, PNG + SVG files.

The paper's comparison (its eight learned methods, discrete-ORCA and the expert) is drawn apart
from the planners added since (cost-to-go models, fine-tuned ones, PIBT baselines), and no
panel carries more than :data:`PANEL_SIZE` series: a reader must tell every curve from every
other by colour *and* marker. Each method keeps its style in every figure.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from itertools import product
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on a server
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from tokf.io import atomic_path  # noqa: E402
from tokf.report.results import METHODS, PAPER_METHODS, method_order  # noqa: E402

PANEL_SIZE = 7  # series per panel at most
# What a learned planner must beat: greedy PIBT, and the same distances under the best model's
# execution.
YARDSTICKS = ("pibt", "no_learning")
# The best models first: the one whose executions the new planners' figure compares.
BEST_MODELS = ("tokf_sage_k3_ctg_mixed", "tokf_sage_k3_ctg_long", "tokf_sage_k3_ctg")
# The new planners' questions, each a panel of the methods that answer it.
QUESTION_PANELS = (
    (
        "what learning adds: the best models beside PIBT's distances",
        (*YARDSTICKS, "tokf_sage_k3_ctg_mixed", "tokf_sage_k3_ctg_long", "cnn_only_ctg_long"),
    ),
    (
        "what the cost-to-go channel adds",
        ("tokf_sage_k3", "sage_k3", "cnn_only", "tokf_sage_k3_ctg", "sage_k3_ctg", "cnn_only_ctg"),
    ),
    (
        "what more data and fine-tuning add",
        (
            "tokf_sage_k3",
            "tokf_sage_k3_long",
            "tokf_sage_k3_ctg",
            "tokf_sage_k3_ctg_long",
            "tokf_sage_k3_ctg_mixed",
            "tokf_sage_k3_ctg_dense",
            "tokf_sage_k3_ctg_dense_all",
        ),
    ),
)

# The paper's panels: its K=3 comparison against the baselines, and K for both GNN families.
PAPER_PANELS = (
    (
        "K=3 against the baselines",
        ("expert", "orca", "cnn_only", "gso_k3", "sage_k3", "tokf_sage_k3"),
    ),
    (
        "K = 1, 2, 3",
        ("sage_k1", "sage_k2", "sage_k3", "tokf_sage_k1", "tokf_sage_k2", "tokf_sage_k3"),
    ),
)

# (colour, marker) of every known method, no two alike; colours differ within each panel.
KNOWN_STYLES: dict[str, tuple[str, str]] = {
    "expert": ("black", "*"),
    "orca": ("tab:green", "s"),
    "cnn_only": ("tab:brown", "D"),
    "gso_k3": ("tab:purple", "P"),
    "sage_k1": ("tab:olive", "v"),
    "sage_k2": ("tab:cyan", "^"),
    "sage_k3": ("tab:blue", "p"),
    "tokf_sage_k1": ("tab:pink", "<"),
    "tokf_sage_k2": ("tab:orange", ">"),
    "tokf_sage_k3": ("tab:red", "o"),
    "pibt": ("black", "s"),
    "no_learning": ("tab:gray", "h"),
    "tokf_sage_k3_long": ("tab:orange", "X"),
    "cnn_only_ctg": ("tab:olive", "H"),
    "sage_k3_ctg": ("tab:pink", "^"),
    "tokf_sage_k3_ctg": ("tab:purple", "8"),
    "cnn_only_ctg_long": ("tab:brown", "d"),
    "tokf_sage_k3_ctg_long": ("tab:green", "v"),
    "tokf_sage_k3_ctg_mixed": ("tab:cyan", "*"),
}
# For any other method (an evaluation folder such as ``<model>-<execution>``): the first pair
# whose colour and marker no other series of its panel has.
SPARE_COLOURS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
    "black",
)
SPARE_MARKERS = ("o", "s", "^", "v", "D", "P", "X", "<", ">", "p", "h", "*", "d")


def line_style(name: str) -> str:
    """TOKF solid, the others dashed, the expert dotted (as the paper's legends)."""
    model = model_of(name)
    if model == "expert":
        return ":"
    method = METHODS.get(model)
    return "-" if method is not None and method.family == "tokf_sage" else "--"


def model_of(name: str) -> str:
    """The model of an evaluation folder's name: ``tokf_sage_k3_ctg-sampled_pibt`` ->
    ``tokf_sage_k3_ctg``."""
    if name in METHODS:
        return name
    head = name.split("-", 1)[0]
    return head if head in METHODS else name


def panel_styles(
    names: Sequence[str], panels: Sequence[Sequence[str]] | None = None
) -> dict[str, dict]:
    """Matplotlib keywords per series of one figure, one look a series throughout: the known
    methods their own style, the others the first spare (colour, marker) whose colour and
    marker no series sharing a panel with it has (``panels``; by default one panel of all)
    and whose pair no series of the figure has."""
    panels = [list(names)] if panels is None else [list(p) for p in panels]
    styles = {name: KNOWN_STYLES[name] for name in names if name in KNOWN_STYLES}
    spare = list(product(SPARE_COLOURS, SPARE_MARKERS))
    for name in names:
        if name in styles:
            continue
        beside = {other for panel in panels if name in panel for other in panel} - {name}
        near = [styles[other] for other in beside if other in styles]
        colours = {colour for colour, _ in near}
        markers = {marker for _, marker in near}
        taken = set(styles.values())
        styles[name] = next(
            (p for p in spare if p[0] not in colours and p[1] not in markers and p not in taken),
            next(p for p in spare if p not in taken),
        )
    return {
        name: {"color": colour, "marker": marker, "linestyle": line_style(name)}
        for name, (colour, marker) in styles.items()
    }


def paper_panels(names: Iterable[str]) -> list[tuple[str, list[str]]]:
    """The paper's panels, each with the methods of ``names`` it holds."""
    names = set(names)
    panels = [(title, [m for m in members if m in names]) for title, members in PAPER_PANELS]
    return [(title, members) for title, members in panels if members]


def new_panels(names: Iterable[str]) -> list[tuple[str, list[str]]]:
    """The planners of ``names`` added since the paper, in panels that answer one question
    each (:data:`QUESTION_PANELS`; a panel needs two of its members to compare); then "what
    the execution adds": the best model and PIBT under every execution they ran
    (``<model>-<execution>`` folders); the new models in no panel yet go to "other planners".
    Other models' other executions are left to the learning page. At most :data:`PANEL_SIZE`
    series a panel."""
    names = method_order(names)
    panels, placed = [], set()
    for title, members in QUESTION_PANELS:
        present = [m for m in members if m in names][:PANEL_SIZE]
        if len(present) >= 2 and any(m not in PAPER_METHODS for m in present):
            panels.append((title, present))
            placed.update(present)
    best = next((m for m in BEST_MODELS if m in names), None)
    executions = []
    for model in (best, *YARDSTICKS):
        if model is not None:
            executions += [n for n in names if n == model or model_of(n) == model and n != model]
    executions = [n for n in dict.fromkeys(executions) if n in names]
    if any(n not in METHODS for n in executions):
        panels.append(("what the execution adds: the best model and PIBT", executions[:PANEL_SIZE]))
        placed.update(executions[:PANEL_SIZE])
    by_execution: dict[str, list[str]] = {}
    for name in names:
        if name not in placed and name not in METHODS and model_of(name) != name:
            by_execution.setdefault(name.split("-", 1)[1], []).append(name)
    for execution, members in by_execution.items():
        for first in range(0, len(members), PANEL_SIZE):
            chunk = members[first : first + PANEL_SIZE]
            panels.append(
                (f"what the execution adds: the models under execution={execution}", chunk)
            )
            placed.update(chunk)
    rest = [m for m in names if m not in PAPER_METHODS and m not in placed]
    for first in range(0, len(rest), PANEL_SIZE):
        panels.append(("other planners", rest[first : first + PANEL_SIZE]))
    return panels


def panel_figure(
    panels: list[tuple[str, list[str]]],
    draw: Callable[[plt.Axes, str, dict], None],
    labels: dict[str, str],
    xlabel: str,
    ylabel: str,
    title: str,
    ylim: tuple[float, float] | None = None,
    reference: tuple[float, str] | None = None,
    columns: int = 1,
) -> plt.Figure:
    """Panels sharing the axes, ``columns`` a row; ``draw(axis, name, style)`` draws one
    series; ``reference``: a horizontal line ``(y, label)`` in each panel. One legend for the
    figure, below it, an entry per series (labels name model and execution, so they are long;
    a method keeps its style in every panel)."""
    rows = -(-len(panels) // columns)
    figure, axes = plt.subplots(
        rows,
        columns,
        figsize=(10 if columns == 1 else 5.2 * columns, 3.4 * rows + 0.3),
        sharex=True,
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    every = [name for _, names in panels for name in names]
    styles = panel_styles(list(dict.fromkeys(every)), [names for _, names in panels])
    entries: dict[str, object] = {}
    for axis, (panel_title, names) in zip(axes.flat, panels):
        for name in names:
            draw(axis, name, {"label": labels.get(name, name), **styles[name]})
        if reference is not None:
            axis.axhline(reference[0], color="grey", linestyle=":", label=reference[1])
        axis.set_title(panel_title, fontsize=9)
        axis.grid(alpha=0.3)
        if ylim is not None:
            axis.set_ylim(*ylim)
        for handle, label in zip(*axis.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    for axis in axes.flat[len(panels) :]:
        axis.set_visible(False)
    for axis in axes[:, 0]:
        axis.set_ylabel(ylabel)
    for axis in axes[-1, :]:
        axis.set_xlabel(xlabel)
    figure.suptitle(title, fontsize=11)
    if entries:
        figure.legend(
            list(entries.values()),
            list(entries),
            loc="outside lower center",
            ncols=1 if columns == 1 else 2,
            fontsize=7,
            frameon=False,
        )
    return figure


def curve_panels(
    summary: pd.DataFrame,
    panels: list[tuple[str, list[str]]],
    labels: dict[str, str],
    column: str,
    x: str,
    xlabel: str,
    ylabel: str,
    title: str,
    ylim: tuple[float, float] | None = None,
    reference: tuple[float, str] | None = None,
    columns: int = 1,
) -> plt.Figure:
    """``column`` against ``x`` per method of ``summary`` (rows ``method``, ``x``, ``column``);
    a method with nothing to draw is left out of its panel's legend."""

    def draw(axis: plt.Axes, name: str, style: dict) -> None:
        rows = summary[summary["method"] == name].sort_values(x)
        if rows[column].notna().any():
            axis.plot(rows[x], rows[column], **style)

    figure = panel_figure(panels, draw, labels, xlabel, ylabel, title, ylim, reference, columns)
    ticks = sorted(summary[x].dropna().unique())
    if len(ticks) <= 12:  # the settings measured (robot counts, epochs), not 22.5 robots
        figure.axes[0].set_xticks(ticks)
    return figure


def bar_figure(
    names: list[str], values: list[float], labels: dict[str, str], ylabel: str, title: str
) -> plt.Figure:
    """One bar per method, in its colour, named below."""
    figure, axis = plt.subplots(figsize=(6.4, 4.0))
    colours = [KNOWN_STYLES.get(model_of(name), ("tab:gray", ""))[0] for name in names]
    axis.bar([labels.get(name, name) for name in names], values, color=colours)
    axis.set_ylabel(ylabel)
    axis.set_title(title)
    axis.tick_params(axis="x", rotation=60, labelsize=7)
    for tick in axis.get_xticklabels():
        tick.set_horizontalalignment("right")
    return figure


def save_figure(
    figure: plt.Figure, out_dir: Path, stem: str, formats: Sequence[str] = (".png", ".svg")
) -> list[Path]:
    """``<stem>.png`` and ``<stem>.svg`` (``formats``) in ``out_dir``, each written atomically;
    closes it."""
    paths = []
    for suffix in formats:
        path = Path(out_dir) / f"{stem}{suffix}"
        with atomic_path(path) as tmp:
            # no date, fixed ids: a figure of the same data is the same file (committed docs)
            metadata = {"Date": None} if suffix == ".svg" else None
            with plt.rc_context({"svg.hashsalt": "tokf"}):
                figure.savefig(tmp, dpi=150, bbox_inches="tight", metadata=metadata)
        paths.append(path)
    plt.close(figure)
    return paths
