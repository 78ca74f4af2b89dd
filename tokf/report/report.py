"""``tokf-report``: the report's pages from finished evaluations and runs, and the same pages of
the data committed under ``docs/data/`` alone.

The front page (``README.md`` of the report, ``docs/results.md``) answers at a glance: for
each benchmark one figure and a verdict generated from the numbers
(:mod:`tokf.report.pages.front`). Everything else is on pages of its own, each a module of
:mod:`tokf.report.pages` (:data:`PAGES`), linked from the front: the paper's reproduction,
learning vs no learning, the execution ablations, the suites in full, the communication
studies and the seeds study. A page lists what it could not show under "Not on this page", so
the main job (evaluation only) and a full reproduction (training too) share one command.
"""

from __future__ import annotations

import dataclasses
import logging
import tempfile
from datetime import UTC, datetime
from pathlib import Path

from tokf.io import atomic_write_text
from tokf.report import lorr
from tokf.report.headline import fill_block, summary_markdown
from tokf.report.pages import (
    Composed,
    Inputs,
    Section,
    communication,
    compose,
    executions,
    learning,
    paper,
    seeds,
    suites,
    write_section,
)
from tokf.report.pages.front import BLOCKS, PAPER_COLUMNS, dense_rows, paper_rows
from tokf.report.pages.suites import crowd_rows
from tokf.tracking import restore_runs

log = logging.getLogger(__name__)

RESULTS_PAGE = "results.md"  # the docs' front page, <docs_dir>/results.md
DOCS_PAGES = "results"  # the docs' other pages and figures, <docs_dir>/results/
DOCS_FILES = ((".png",), False)  # the docs' pages write their figures as PNG, no table files
PAGES = (paper.PAGE, learning.PAGE, executions.PAGE, suites.PAGE, communication.PAGE, seeds.PAGE)


def front_page(
    inputs: Inputs, title: str, header: str, pages: list[Composed], prefix: str = ""
) -> tuple[str, list[Section]]:
    """The front page: each benchmark's block (figure and verdict), the pages beside it
    (``prefix``: where they are, relative to it), and what is missing."""
    blocks, missing = [], []
    for make, absent in BLOCKS:
        block = make(inputs, prefix)
        if block is None:
            if absent is not None:
                missing.append(absent.format(inputs=inputs))
        else:
            blocks.append(block)
    written = [c for c in pages if c.text is not None]
    more = "\n".join(f"- [{c.page.title}]({prefix}{c.page.file}): {c.page.about}" for c in written)
    for page in pages:
        if page.text is None:
            why = f" ({'; '.join(page.missing)})" if page.missing else ""
            missing.append(f"{page.page.title}: nothing to show yet{why}")
    text = (
        f"# {title}\n\n{header}"
        + "\n".join(block.text for block in blocks)
        + f"\n## More\n\n{more}\n"
        + (
            "\n## Not on this page\n\n" + "\n".join(f"- {m}" for m in missing) + "\n"
            if missing
            else ""
        )
    )
    return text, blocks


def write_pages(inputs: Inputs, out_dir: Path, docs: bool = False) -> list[Composed]:
    """Every page of :data:`PAGES` that has something to show, its files beside it (``docs``:
    its figures alone, as PNG)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    # the docs' pages show the committed data: what no run gave is not theirs to list
    composed = [compose(page, inputs, missing=not docs) for page in PAGES]
    for page in composed:
        if page.text is None:
            continue
        for section in page.sections:
            write_section(section, out_dir, *DOCS_FILES if docs else ())
        atomic_write_text(out_dir / page.page.file, page.text)
    return composed


def committed_inputs(inputs: Inputs, out_dir: Path, nowhere: Path) -> Inputs:
    """``inputs`` with no runs (``nowhere`` is an empty folder): the committed data alone."""
    return dataclasses.replace(
        inputs,
        eval_dir=nowhere,
        runs_dir=nowhere,
        out_dir=out_dir,
        logged_dir=None,
        _evaluations={},
    )


def merge_committed(inputs: Inputs) -> None:
    """The runs found join the committed rows the docs are made from: the League of Robot
    Runners' (by instance); Fig 5's summary (``paper_csv``) and the dense crowds'
    (``dense_csv``), each replaced by a new evaluation."""
    if inputs.lorr_csv is not None:
        rows = lorr.merged_rows(inputs.eval_dir, inputs.lorr_csv)
        if not rows.empty:
            lorr.write_rows(rows, inputs.lorr_csv)
    dense_runs = crowd_rows(inputs, inputs.dense_data, splits="test_*") is not None
    if inputs.dense_csv is not None and dense_runs:
        text = dense_rows(inputs).to_csv(index=False, float_format="%.4f")
        atomic_write_text(inputs.dense_csv, text)
    if inputs.paper_csv is not None and inputs.agents_summary is not None:
        rows = paper_rows(inputs)
        if not rows.empty and (rows["eval_data"] == inputs.agents_data).all():
            ordered = rows.sort_values(["method", "num_agents"])[PAPER_COLUMNS]
            atomic_write_text(inputs.paper_csv, ordered.to_csv(index=False, float_format="%.4f"))


def write_docs(inputs: Inputs, docs_dir: Path, readme: str | Path | None) -> None:
    """``<docs_dir>/results.md`` and its pages under ``<docs_dir>/results/`` from the committed
    data alone, so they are the same on every machine that has it; then ``readme``'s
    generated block gets the summary table. Everything is made before anything is written."""
    if inputs.headline_csv is None or not Path(inputs.headline_csv).is_file():
        raise ValueError(f"docs_dir={docs_dir}: no headline results ({inputs.headline_csv})")
    merge_committed(inputs)
    filled = None if readme is None else fill_block(readme, summary_markdown(inputs.headline_csv))
    pages_dir = Path(docs_dir) / DOCS_PAGES
    with tempfile.TemporaryDirectory() as nowhere:
        committed = committed_inputs(inputs, pages_dir, Path(nowhere))
        composed = write_pages(committed, pages_dir, docs=True)
        for page in composed:
            page.missing = []
        text, blocks = front_page(
            committed,
            "Results",
            "Written by `tokf-report docs_dir=docs` from the data committed under `docs/data/` "
            "(edit the data, not this page): for each benchmark one figure and a verdict "
            "generated from the numbers; every row with the command that measures it on "
            f"[the execution page]({DOCS_PAGES}/{executions.PAGE.file}).\n\n",
            composed,
            prefix=f"{DOCS_PAGES}/",
        )
    for block in blocks:
        write_section(block, pages_dir, *DOCS_FILES)
    atomic_write_text(Path(docs_dir) / RESULTS_PAGE, text)
    log.info("docs -> %s", Path(docs_dir) / RESULTS_PAGE)
    if filled is not None:
        atomic_write_text(readme, filled)
        log.info("summary table -> %s", readme)


def build_report(
    eval_dir: str | Path,
    runs_dir: str | Path,
    zoo_dir: str | Path,
    out_dir: str | Path,
    agents_data: str = "gen_agents",
    size_data: str = "gen_size",
    experiment: str = "cpu",
    machine: str = "",
    li_data: str = "li_agents",
    scale_data: str = "scale",
    dense_data: str = "dense",
    seeds_csv: str | Path | None = None,
    comm_dir: str | Path | None = None,
    headline_csv: str | Path | None = None,
    headline_suites_csv: str | Path | None = None,
    docs_dir: str | Path | None = None,
    readme: str | Path | None = None,
    lorr_csv: str | Path | None = None,
    paper_csv: str | Path | None = None,
    wandb_dir: str | Path | None = None,
    dense_csv: str | Path | None = None,
) -> Path:
    """Write every page that the finished runs allow, and the front page (``README.md``).

    ``seeds_csv``: the seeds study's committed per-run table; ``comm_dir``: the folder of the
    communication studies' (``<study>_per_run.csv``); ``headline_csv`` (and
    ``headline_suites_csv``, what each suite is): the committed headline results;
    ``lorr_csv``, ``paper_csv``, ``dense_csv``: the League of Robot Runners', Fig 5's and the
    dense crowds' committed rows. With
    ``docs_dir``, the runs found join those rows and the docs pages are written from them
    (:func:`write_docs`). ``wandb_dir``: evaluations logged to W&B there
    (``tokf-evaluate tracking=wandb``) join those of ``eval_dir``.
    """
    out_dir = Path(out_dir)

    def path(value: str | Path | None) -> Path | None:
        return None if value is None else Path(value)

    inputs = Inputs(
        eval_dir=Path(eval_dir),
        runs_dir=Path(runs_dir),
        zoo_dir=Path(zoo_dir),
        out_dir=out_dir,
        agents_data=agents_data,
        size_data=size_data,
        li_data=li_data,
        scale_data=scale_data,
        dense_data=dense_data,
        experiment=experiment,
        seeds_csv=path(seeds_csv),
        comm_dir=path(comm_dir),
        headline_csv=path(headline_csv),
        headline_suites_csv=path(headline_suites_csv),
        lorr_csv=path(lorr_csv),
        paper_csv=path(paper_csv),
        dense_csv=path(dense_csv),
    )
    with tempfile.TemporaryDirectory() as logged:
        if wandb_dir is not None:
            restore_runs(wandb_dir, logged)
            inputs.logged_dir = Path(logged)
        return write_report(inputs, machine, docs_dir, readme)


def write_report(
    inputs: Inputs, machine: str = "", docs_dir: str | Path | None = None, readme=None
) -> Path:
    """The report of ``inputs`` in ``inputs.out_dir`` (and, with ``docs_dir``, the docs)."""
    out_dir = inputs.out_dir
    if docs_dir is not None:
        write_docs(inputs, Path(docs_dir), readme)
    composed = write_pages(inputs, out_dir)
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    text, blocks = front_page(
        inputs,
        "tokf report",
        f"Written by `tokf-report` on {stamp}"
        + (f" on {machine}" if machine else "")
        + ": for each benchmark one figure and a verdict generated from the numbers; the "
        "pages below have the rest.\n\n",
        composed,
    )
    for block in blocks:
        write_section(block, out_dir)
    readme_path = out_dir / "README.md"
    atomic_write_text(readme_path, text)
    shown = sum(c.text is not None for c in composed)
    log.info("report -> %s (%d blocks, %d pages)", readme_path, len(blocks), shown)
    return readme_path


def every_page(out_dir: str | Path) -> str:
    """The text of every page of a report folder, the front first (for readers and tests)."""
    out_dir = Path(out_dir)
    others = sorted(p for p in out_dir.glob("*.md") if p.name != "README.md")
    front = [out_dir / "README.md"] if (out_dir / "README.md").is_file() else []
    return "\n".join(p.read_text() for p in front + others)
