"""The headline results: committed data rendered as one table per suite, each row with the
command that measures it, written to results.md and (docs_dir) docs/results.md."""

from __future__ import annotations

import shlex
import shutil
from pathlib import Path

import pandas as pd
import pytest

from tokf.report.headline import COLUMNS, MEASURED, OPTIONAL, load_headline
from tokf.report.report import build_report, every_page
from tokf.rollout.execution import Execution
from tokf.rollout.policy import PLANNERS
from tokf.rollout.rhcr import RhcrConfig

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "data"
HEADLINE = """suite,method,execution,num_agents,metric,value,source,command
grid,pibt,"argmax, pibt",8,CSR,0.99,measured,tokf-evaluate suite=grid policy=pibt out_dir=o/pibt
grid,pibt,"argmax, pibt",16,CSR,0.97,measured,tokf-evaluate suite=grid policy=pibt out_dir=o/pibt
grid,tokf_sage_k3,"argmax, naive",8,CSR,0.15,measured,tokf-evaluate suite=grid policy=tokf_sage_k3
grid,LaCAM,,8,CSR,1.00,published: the suite's authors,
grid,LaCAM,,16,CSR,1.00,published: the suite's authors,
test,cnn_only,"argmax, naive",10,SR,0.235,measured,tokf-evaluate policy=cnn_only instances=t
test,cnn_only,"argmax, naive",10,FI,0.035,measured,tokf-evaluate policy=cnn_only instances=t
"""
SUITES = """suite,title,setting
grid,A grid suite,Episodes on a grid.
"""


@pytest.fixture
def headline(tmp_path) -> tuple[Path, Path]:
    (tmp_path / "headline.csv").write_text(HEADLINE)
    (tmp_path / "suites.csv").write_text(SUITES)
    return tmp_path / "headline.csv", tmp_path / "suites.csv"


def test_headline_is_a_table_per_suite_with_how_to_measure_each_row(tmp_path, headline):
    headline_csv, suites_csv = headline
    out, docs = tmp_path / "report", tmp_path / "docs"
    readme = build_report(
        tmp_path / "eval",
        tmp_path / "runs",
        tmp_path / "zoo",
        out,
        headline_csv=headline_csv,
        headline_suites_csv=suites_csv,
        docs_dir=docs,
    )
    page = (out / "executions.md").read_text()  # every row, on the execution page
    assert (docs / "results" / "executions.md").read_text() == page  # docs_dir: the same page
    grid = page.split("## A grid suite")[1].split("\n## ")[0]
    assert "Episodes on a grid." in grid
    table = [line for line in grid.splitlines() if line.startswith("| ")]
    assert table[0] == "| method · execution (CSR by number of agents) | 8 | 16 |"
    # rows: method and execution in the file's order; a value not stated is left blank
    assert table[2] == "| PIBT (greedy, nothing learned) · argmax, pibt | 0.99 | 0.97 |"
    assert table[3] == "| TOKF-GraphSAGE (K=3) · argmax, naive | 0.15 |  |"
    assert table[4] == "| LaCAM | 1.00 | 1.00 |"  # values as written, precision kept
    assert (
        "- PIBT (greedy, nothing learned) · argmax, pibt: "
        "`tokf-evaluate suite=grid policy=pibt out_dir=o/pibt`" in grid
    )
    assert "- LaCAM: published: the suite's authors" in grid
    # one number of agents and two metrics: a column per metric; a suite with no title: its name
    test = page.split("## test")[1]
    assert "| method · execution | SR | FI |" in test
    assert "| CNN-only · argmax, naive | 0.235 | 0.035 |" in test
    front = (docs / "results.md").read_text()  # the docs' front page links the others
    assert "](results/executions.md)" in front and "## POGEMA" not in front  # not its suites
    assert "Written by `tokf-report docs_dir=docs`" in front and " UTC" not in front
    assert "UTC" in readme.read_text()  # the report's own front page says when it was made


def test_docs_dir_without_headline_data_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="no headline results"):
        build_report(tmp_path, tmp_path, tmp_path, tmp_path / "r", docs_dir=tmp_path / "docs")


def own_execution(policy: str) -> Execution:
    """What a policy runs with before any execution= (as tokf.load_policy gives it)."""
    from tokf.rollout.policy import load_policy

    return load_policy(policy).execution


def test_committed_headline_commands_run_the_execution_each_row_names():
    rows = load_headline(DATA / "headline.csv")
    assert list(rows.columns) == [*COLUMNS, *OPTIONAL]
    errors = pd.to_numeric(rows["stderr"].replace("", None))  # a number where measured
    assert (errors.dropna() >= 0).all()
    assert (rows.loc[errors.notna(), "source"] == MEASURED).all()
    assert not rows.duplicated(["suite", "method", "execution", "num_agents", "metric"]).any()
    pd.to_numeric(rows["value"])  # every value a number
    measured = rows[rows["source"] == MEASURED]
    assert (rows.loc[rows["source"] != MEASURED, "command"] == "").all()
    for (method, execution, command), _ in measured.groupby(["method", "execution", "command"]):
        words = shlex.split(command)
        policy = method.split("-", 1)[0] if method.startswith("rhcr-") else method
        assert words[0] == "tokf-evaluate" and f"policy={policy}" in words
        settings: dict = {}
        planner: dict = {}  # rhcr.<key>=...: a variant named by what it changes (rhcr-window15)
        for word in words:
            key, _, value = word.partition("=")
            if key.startswith("rhcr."):
                planner[key.removeprefix("rhcr.")] = float(value)
            elif key == "execution":
                settings.update(Execution.changes(value))  # a preset of conf/execution
            elif key.startswith("execution."):
                settings[key.removeprefix("execution.")] = {"true": True, "false": False}.get(
                    value, int(value) if value.isdigit() else value
                )
        if policy in PLANNERS:  # plans its own moves: no execution to name or set
            assert execution == "" and not settings, command
            assert policy != "rhcr" or RhcrConfig(**planner).name() == method, command
            continue
        assert own_execution(method).override(settings).label() == execution, command


def test_committed_results_pages_are_generated_from_the_committed_data(tmp_path, monkeypatch):
    # The committed data, copied: the pages name it as conf/report.yaml does (relative), and a
    # run of the report rewrites the rows it merges, which must not touch the checkout.
    shutil.copytree(ROOT / "docs" / "data", tmp_path / "docs" / "data")
    (tmp_path / "tokf").mkdir()
    (tmp_path / "tokf" / "zoo").symlink_to(ROOT / "tokf" / "zoo")  # the shipped cards
    monkeypatch.chdir(tmp_path)
    build_report(
        tmp_path / "eval",
        tmp_path / "runs",
        "tokf/zoo",
        tmp_path / "report",
        seeds_csv="docs/data/seeds_per_run.csv",
        comm_dir="docs/data",
        headline_csv="docs/data/headline.csv",
        headline_suites_csv="docs/data/headline_suites.csv",
        lorr_csv="docs/data/lorr2023.csv",
        paper_csv="docs/data/paper_fig5.csv",
        dense_csv="docs/data/dense_crowds.csv",
        docs_dir="docs",
    )
    made = sorted(p.relative_to(tmp_path) for p in (tmp_path / "docs").rglob("*.md"))
    committed = sorted(p.relative_to(ROOT) for p in (ROOT / "docs" / "results").glob("*.md"))
    assert set(committed) <= set(made)
    assert "## Communication at density" in (tmp_path / "docs/results/communication.md").read_text()
    for page in [Path("docs/results.md"), *committed]:
        assert (tmp_path / page).read_text() == (ROOT / page).read_text(), (
            f"{page} is out of date: run `tokf-report docs_dir=docs`"
        )
    for data in (tmp_path / "docs" / "data").iterdir():  # nothing merged from no runs
        assert data.read_text() == (ROOT / "docs" / "data" / data.name).read_text(), data.name
    assert len((tmp_path / "docs" / "results.md").read_text().splitlines()) <= 150


def test_the_readme_block_is_filled_and_a_readme_without_one_is_left_alone(tmp_path):
    from tokf.report.headline import BLOCK_END, BLOCK_START

    headline = [tmp_path / "headline.csv"]
    headline[0].write_text(HEADLINE.replace("grid,", "pogema_random,"))
    readme = tmp_path / "README.md"
    readme.write_text(f"# t\n\nbefore\n{BLOCK_START} (generated) -->\nstale\n{BLOCK_END}\nafter\n")
    build_report(
        tmp_path / "eval", tmp_path / "runs", tmp_path / "zoo", tmp_path / "report",
        headline_csv=headline[0], docs_dir=tmp_path / "docs", readme=readme,
    )  # fmt: skip
    text = every_page(readme.parent)
    assert "stale" not in text and text.startswith("# t\n\nbefore\n") and text.endswith("after\n")
    assert "| PIBT (greedy, nothing learned) · argmax, pibt | 0.97 |" in text  # at 16 agents
    assert "cnn_only" not in text and "CNN-only" not in text  # the POGEMA suites only
    plain = tmp_path / "plain.md"
    plain.write_text("# no block\n")
    (tmp_path / "docs" / "results.md").unlink()
    with pytest.raises(ValueError, match="no generated block"):
        build_report(
            tmp_path / "eval", tmp_path / "runs", tmp_path / "zoo", tmp_path / "report",
            headline_csv=headline[0], docs_dir=tmp_path / "docs", readme=plain,
        )  # fmt: skip
    assert plain.read_text() == "# no block\n"
    assert not (tmp_path / "docs" / "results.md").exists()  # nothing written


def test_the_committed_readme_holds_the_summary_of_the_committed_data():
    from tokf.report.headline import fill_block, summary_markdown

    readme = ROOT / "README.md"
    summary = summary_markdown(DATA / "headline.csv")
    assert fill_block(readme, summary) == every_page(readme.parent), (
        "README.md's results block is out of date: run `tokf-report docs_dir=docs`"
    )
