"""The report's pages: each page is a module of :mod:`tokf.report.pages` with its sections.

A section reads what it needs from :class:`Inputs` and returns a :class:`Section` (its Markdown
and the files it writes beside the page), or ``None`` when its inputs are absent (then listed
under the page's "Not on this page"); a :class:`Page` is a file, a title and its sections in
order. The front page (:mod:`tokf.report.pages.front`) links every other.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from tokf.io import atomic_write_text
from tokf.report import figures, results
from tokf.report.communication import CommunicationStudy

log = logging.getLogger(__name__)


@dataclass
class Inputs:
    """What the report reads (``conf/report.yaml``); each source is loaded once, when a
    section first asks for it."""

    eval_dir: Path
    runs_dir: Path
    zoo_dir: Path
    out_dir: Path
    agents_data: str = "gen_agents"
    size_data: str = "gen_size"
    li_data: str = "li_agents"
    scale_data: str = "scale"
    dense_data: str = "dense"
    levers_data: str = "levers"
    experiment: str = "cpu"
    seeds_csv: Path | None = None
    comm_dir: Path | None = None  # the communication studies' committed <study>_per_run.csv
    headline_csv: Path | None = None
    headline_suites_csv: Path | None = None
    lorr_csv: Path | None = None  # the League of Robot Runners' committed rows
    paper_csv: Path | None = None  # Fig 5's committed summary (the front page's reproduction)
    dense_csv: Path | None = None  # the dense crowds' committed rows (the front page's block)
    logged_dir: Path | None = None  # evaluations read back from W&B (tokf.tracking.restore_runs)
    _evaluations: dict[str, pd.DataFrame] = field(default_factory=dict, repr=False)

    def committed_runs(self, study: CommunicationStudy) -> Path | None:
        """Where ``study``'s committed per-run rows are (None without ``comm_dir``)."""
        return None if self.comm_dir is None else self.comm_dir / f"{study.name}_per_run.csv"

    def evaluations(self, eval_data: str) -> pd.DataFrame:
        """:func:`results.load_evaluations` of ``eval_data``, read once."""
        if eval_data not in self._evaluations:
            cases = results.load_evaluations(self.eval_dir, eval_data)
            if self.logged_dir is not None:
                # W&B's runs fill in what eval_dir lacks; a folder in both is eval_dir's
                logged = results.load_evaluations(self.logged_dir, eval_data)
                if not logged.empty and not cases.empty:
                    ran = set(zip(cases["split"], cases["method"]))
                    keep = [key not in ran for key in zip(logged["split"], logged["method"])]
                    logged = logged[keep]
                found = [frame for frame in (cases, logged) if not frame.empty]
                cases = pd.concat(found, ignore_index=True) if found else pd.DataFrame()
            self._evaluations[eval_data] = cases
        return self._evaluations[eval_data]

    @cached_property
    def agents_summary(self) -> pd.DataFrame | None:
        """Figs 5-6's summary (a row per method and robot count), None without evaluations."""
        cases = self.evaluations(self.agents_data)
        return None if cases.empty else results.by_num_agents(cases)

    @cached_property
    def training(self) -> dict[str, dict]:
        return results.load_training(self.runs_dir, self.zoo_dir, self.experiment)

    @cached_property
    def zoo_test(self) -> pd.DataFrame:
        return results.zoo_test_table(self.zoo_dir)

    @cached_property
    def thetas(self) -> pd.DataFrame:
        return results.theta_table(self.training)


@dataclass
class Section:
    """One part of the report: its Markdown, the files it writes beside the README (name ->
    text), its figures (stem -> figure, written as PNG and SVG) and notes for the "Not in
    this report" list."""

    text: str
    files: dict[str, str] = field(default_factory=dict)
    figures: dict[str, plt.Figure] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def labelled(table: pd.DataFrame, names: dict[str, str]) -> pd.DataFrame:
    """``table`` with its rows (methods) named as every figure and table names them."""
    table = table.copy()
    table.index = [names.get(name, results.method_label(name)) for name in table.index]
    table.index.name = "method"
    return table


def case_labels(cases: pd.DataFrame) -> dict[str, str]:
    """The label of each method of ``cases``: its model and the execution it ran with."""
    if cases.empty:
        return {}
    return results.labels(cases["method"].unique(), results.executions(cases))


def image_links(stems: list[str], alt: str, prefix: str = "") -> str:
    """Markdown images of ``stems`` (PNG files beside the page, or under ``prefix``)."""
    return " ".join(f"![{alt}]({prefix}{stem}.png)" for stem in stems)


def write_section(
    section: Section,
    out_dir: Path,
    formats: tuple[str, ...] = (".png", ".svg"),
    tables: bool = True,
) -> None:
    """A section's figures (in ``formats``) and, with ``tables``, its files, each written
    atomically."""
    if tables:
        for name, text in section.files.items():
            atomic_write_text(out_dir / name, text)
    for stem, figure in section.figures.items():
        figures.save_figure(figure, out_dir, stem, formats)


SectionMaker = Callable[[Inputs], "Section | None"]


@dataclass(frozen=True)
class Page:
    """One page of the report: its file, its title, what it answers (the front page's list of
    pages says it), and its sections in order, each with the line it leaves under "Not on this
    page" when it has nothing to show (formatted with the inputs), or None where its absence
    needs no word."""

    file: str
    title: str
    about: str
    sections: tuple[tuple[SectionMaker, str | None], ...]


@dataclass
class Composed:
    """A page made from the inputs: its Markdown (None: no section had anything to show), the
    sections that did, and what is missing."""

    page: Page
    text: str | None
    sections: list[Section]
    missing: list[str]


def compose(page: Page, inputs: Inputs, header: str = "", missing: bool = True) -> Composed:
    """``page``'s sections from ``inputs``; its Markdown under its title, ``header`` first,
    and (``missing``) what has nothing to show listed at the end."""
    sections, absent_lines = [], []
    for make, absent in page.sections:
        section = make(inputs)
        if section is None:
            if absent is not None:
                absent_lines.append(absent.format(inputs=inputs))
            continue
        sections.append(section)
        absent_lines += section.notes
    if not sections:
        return Composed(page, None, [], absent_lines)
    text = f"# {page.title}\n\n" + header + "\n".join(section.text for section in sections)
    if missing and absent_lines:
        listed = "\n".join(f"- {m}" for m in absent_lines)
        text += f"\n## Not on this page\n\n{listed}\n"
    return Composed(page, text, sections, absent_lines)
