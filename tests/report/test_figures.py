"""Figures a reader can read: the paper's methods apart from the new planners, a handful of
series a panel, each with its own colour and marker, named with model and execution alike in
every figure and table."""

from __future__ import annotations

import io
import json
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import pytest
from test_report import write_eval

from tokf.report import figures, results
from tokf.report.pages import Inputs
from tokf.report.pages import paper as paper_page
from tokf.rollout.execution import Execution

BEST = Execution().override("pibt_give_way_make_way_until_goal")
# Every shipped method, greedy PIBT, and folders of a model under another execution: more
# series than one axis can carry.
RAN_WITH = {
    "expert": None,
    "orca": None,
    **{name: Execution() for name in results.PAPER_METHODS if name not in ("expert", "orca")},
    "pibt": Execution(shield="pibt"),
    "tokf_sage_k3_long": Execution(action_selection="sample"),
    **{
        name: Execution(action_selection="sample", shield="pibt")
        for name in (
            "cnn_only_ctg",
            "sage_k3_ctg",
            "tokf_sage_k3_ctg",
            "cnn_only_ctg_long",
            "tokf_sage_k3_ctg_long",
        )
    },
    "tokf_sage_k3_ctg_mixed": BEST,
    "tokf_sage_k3_ctg_mixed-sample_pibt": Execution(action_selection="sample", shield="pibt"),
    "tokf_sage_k3-sample": Execution(action_selection="sample"),
    "pibt-make_way": Execution(shield="pibt", swap=True, make_way=True),
}


@pytest.fixture
def inputs(tmp_path) -> Inputs:
    root = tmp_path / "eval"
    for index, (method, execution) in enumerate(RAN_WITH.items()):
        for num_agents in (10, 20, 40):
            successes = [(index + case + num_agents // 10) % 3 > 0 for case in range(3)]
            write_eval(root, "gen_agents", f"agents_{num_agents:03d}", method, successes)
            summary = root / "gen_agents" / f"agents_{num_agents:03d}" / method / "summary.json"
            summary.write_text(json.dumps({"execution": execution and execution.to_dict()}))
    return Inputs(root, tmp_path / "runs", tmp_path / "zoo", tmp_path / "report")


def series(figure: plt.Figure) -> list[list[tuple[str, str, str]]]:
    """Per panel, (label, colour, marker) of each method's line (the reference lines aside)."""
    return [
        [
            (line.get_label(), str(line.get_color()), str(line.get_marker()))
            for line in axis.get_lines()
            if not line.get_label().startswith("_") and line.get_label() != "paper's max"
        ]
        for axis in figure.axes
    ]


def test_each_panel_tells_every_method_apart_by_colour_and_marker(inputs):
    section = paper_page.comparison_section(inputs)
    assert set(section.figures) == {
        f"{stem}{part}"
        for stem in ("fig5_success_rate", "fig6_flowtime_increase", "fig5b_robots_on_goal")
        for part in ("", "_new_planners")
    }
    style_of: dict[str, tuple[str, str]] = {}
    drawn = set()
    for stem, figure in section.figures.items():
        for panel in series(figure):
            assert 0 < len(panel) <= figures.PANEL_SIZE, stem
            labels, colours, markers = zip(*panel)
            assert len(set(labels)) == len(labels), (stem, labels)
            assert len(set(colours)) == len(colours), (stem, panel)
            assert len(set(markers)) == len(markers), (stem, panel)
            for label, colour, marker in panel:
                # one method, one look, in every figure
                assert style_of.setdefault(label, (colour, marker)) == (colour, marker)
                drawn.add(label)
        plt.close(figure)
    names = results.labels(RAN_WITH, {m: e.label() if e else "" for m, e in RAN_WITH.items()})
    assert drawn == set(names.values())  # every method is drawn somewhere
    # the paper's model and the fine-tuned one no longer look alike
    paper, tuned = names["tokf_sage_k3"], names["tokf_sage_k3_ctg_mixed"]
    assert style_of[paper] != style_of[tuned]


def test_the_papers_methods_are_drawn_apart_from_the_new_planners(inputs):
    section = paper_page.comparison_section(inputs)
    names = results.labels(RAN_WITH, {m: e.label() if e else "" for m, e in RAN_WITH.items()})
    paper = {names[m] for m in results.PAPER_METHODS}
    in_paper = {
        label for panel in series(section.figures["fig5_success_rate"]) for label, *_ in panel
    }
    in_new = {
        label
        for panel in series(section.figures["fig5_success_rate_new_planners"])
        for label, *_ in panel
    }
    assert in_paper == paper
    # the paper's models in the new figure only as the base of "what cost-to-go adds"
    assert in_new & paper <= {names[m] for m in ("tokf_sage_k3", "sage_k3", "cnn_only")}
    # each panel of the new planners answers one question, named in its title; greedy PIBT,
    # the yardstick, beside the best models; one legend for the figure, none in the panels
    new = section.figures["fig5_success_rate_new_planners"]
    titles = [axis.get_title() for axis in new.axes]
    assert all(t.startswith(("what ", "other planners")) for t in titles), titles
    assert names["pibt"] in [label for label, *_ in series(new)[0]]
    for figure in section.figures.values():
        assert len(figure.legends) == 1 and all(a.get_legend() is None for a in figure.axes)
        plt.close(figure)


def test_labels_name_model_and_execution_alike_in_figures_and_tables(inputs):
    section = paper_page.comparison_section(inputs)
    table = pd.read_csv(io.StringIO(section.files["table_comparison.csv"]), index_col=0)
    tuned = "TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on crowds · " + BEST.label()
    sampled = "TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on crowds · sample, pibt"
    assert {tuned, sampled, "TOKF-GraphSAGE (K=3) · argmax, naive"} <= set(table.index)
    assert "Expert (CBS; ECBS beyond its budget)" in table.index  # plans its own moves
    legends = {
        label
        for figure in section.figures.values()
        for panel in series(figure)
        for label, *_ in panel
    }
    assert legends == set(table.index)
    for figure in section.figures.values():
        plt.close(figure)


def test_execution_is_read_from_results_then_summary_then_the_two_old_columns(tmp_path):
    frame = pd.DataFrame({"action_selection": ["sample"], "shield": ["pibt"]})
    summary = tmp_path / "summary.json"
    assert results.ran_with(frame, summary) == "sample, pibt"  # the oldest evaluations
    summary.write_text(json.dumps({"execution": BEST.to_dict()}))
    assert results.ran_with(frame, summary) == BEST.label()
    labelled = frame.assign(**Execution(swap=True, shield="pibt").columns())
    assert results.ran_with(labelled, summary) == "argmax, pibt, swap"
    assert results.ran_with(pd.DataFrame({"shield": [float("nan")]}), Path("none")) == ""


def test_a_panel_gives_unknown_methods_styles_no_other_series_has():
    names = ["pibt", "a", "b", "tokf_sage_k3_ctg", "c", "d"]
    styles = figures.panel_styles(names)
    assert len({s["color"] for s in styles.values()}) == len(names)
    assert len({s["marker"] for s in styles.values()}) == len(names)
    many = [f"planner_{i}" for i in range(14)]
    panels = figures.new_panels(["pibt", *many])
    assert all(len(members) <= figures.PANEL_SIZE for _, members in panels)
    assert sorted(m for _, members in panels for m in members) == sorted(["pibt", *many])
    # a style per series for the whole figure, never shared within a panel
    chunks = [members for _, members in panels]
    styles = figures.panel_styles(["pibt", *many], chunks)
    for chunk in chunks:
        assert len({styles[m]["color"] for m in chunk}) == len(chunk)
        assert len({styles[m]["marker"] for m in chunk}) == len(chunk)
