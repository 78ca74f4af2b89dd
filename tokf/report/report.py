"""``tokf-report``: the paper's figures (PNG + SVG) and tables (CSV + Markdown), a README that
sets our numbers beside the paper's (SPEC §8) and says where they differ, and the headline
results page (``results.md``) from the data committed under ``docs/data/``.

The report is a list of sections (:data:`SECTIONS`): each reads what it needs from
:class:`Inputs` and returns its Markdown and the files it writes beside it, or ``None`` when
its inputs are absent (then listed under "Not in this report"), so the main job (evaluation
only) and a full reproduction (training too) share one command. Figures are drawn by
:mod:`tokf.report.figures`, tables formatted by :mod:`tokf.report.tables`, the paper's claims
judged by :mod:`tokf.report.claims`.
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from functools import cached_property
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from tokf.io import atomic_write_text
from tokf.report import communication, figures, learning, lorr, results
from tokf.report.claims import claim_lines, seed_lines, verdict
from tokf.report.headline import fill_block, headline_markdown, summary_markdown
from tokf.report.tables import frame_markdown, rows_not_in, table_files

log = logging.getLogger(__name__)

# The seed paper's reported numbers (SPEC §8).
PAPER_MAX_DR_AGENTS = 10.82  # Fig 9: at most, over 20-60 agents (%)
PAPER_DR_BY_SIZE = {10: -0.97, 15: 0.22, 20: 0.0, 25: 1.30, 30: 3.14}  # Table 2 (%)
PAPER_TRAIN_HOURS = {"tokf_sage": 7.0, "sage": 20.0}  # Fig 8: 100 epochs, RTX 3090
TRAIN_AGENTS, TRAIN_SIZE = 10, 20
# The published rows of a POGEMA suite.csv: the MAPF track's, then the lifelong track's.
PUBLISHED_SUITE_ROWS = ["LaCAM", "SCRIMP", "DCC", "MAPF-GPT-DDG", "MAMBA"]
PUBLISHED_SUITE_ROWS += ["RHCR", "Follower", "MATS-LP", "ASwitcher", "LSwitcher"]
LIFELONG_SUITES = "pogema_lmapf_*"  # their measure is throughput, not CSR and SoC
RESULTS_PAGE = "results.md"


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
    _evaluations: dict[str, pd.DataFrame] = field(default_factory=dict, repr=False)

    def committed_runs(self, study: CommunicationStudy) -> Path | None:
        """Where ``study``'s committed per-run rows are (None without ``comm_dir``)."""
        return None if self.comm_dir is None else self.comm_dir / f"{study.name}_per_run.csv"

    def evaluations(self, eval_data: str) -> pd.DataFrame:
        """:func:`results.load_evaluations` of ``eval_data``, read once."""
        if eval_data not in self._evaluations:
            self._evaluations[eval_data] = results.load_evaluations(self.eval_dir, eval_data)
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


# ----- the headline results ----------------------------------------------------------------


def results_page(inputs: Inputs) -> str | None:
    """The headline results page (``results.md``, ``docs/results.md``): the headline tables,
    the seeds study, the communication studies and the League of Robot Runners' table, from
    committed data files only, so the page is the same on every machine that has them."""
    if inputs.headline_csv is None or not Path(inputs.headline_csv).is_file():
        return None
    seeds = seeds_section_of(pd.DataFrame(), [], inputs.seeds_csv)
    studies = [
        (communication_section_of(study, pd.DataFrame(), [], inputs.committed_runs(study)), study)
        for study in COMMUNICATION_STUDIES
    ]
    studies = [(section, study) for section, study in studies if section is not None]
    committed = [inputs.headline_csv] + [inputs.seeds_csv] * bool(seeds)
    committed += [inputs.committed_runs(study) for _, study in studies]
    lorr_text = lorr.lorr_markdown(lorr.committed_rows(inputs.lorr_csv), level=2)
    if lorr_text is not None:
        committed.append(inputs.lorr_csv)
    names = [f"`{path}`" for path in committed]
    data = names[-1] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"
    return (
        "# Headline results\n\n"
        f"Written by `tokf-report docs_dir=docs` from {data}: edit the data, not this page. "
        "Each method is named with the execution it ran with (`conf/execution/`); each row "
        "says the command that measures it.\n\n"
        + headline_markdown(inputs.headline_csv, inputs.headline_suites_csv, level=2)
        + ("\n" + seeds.text if seeds else "")
        + "".join("\n" + section.text for section, _ in studies)
        + ("\n" + lorr_text if lorr_text else "")
    )


def headline_section(inputs: Inputs) -> Section | None:
    """The headline tables, and ``results.md`` (:func:`results_page`) beside the README."""
    page = results_page(inputs)
    if page is None:
        return None
    return Section(
        "## Headline results\n\n"
        f"From `{inputs.headline_csv}` (the page alone: [{RESULTS_PAGE}]({RESULTS_PAGE})).\n\n"
        + headline_markdown(inputs.headline_csv, inputs.headline_suites_csv, level=3),
        files={RESULTS_PAGE: page},
    )


# ----- the paper's figures and tables --------------------------------------------------------


def split_figures(
    summary: pd.DataFrame, names: dict[str, str], stem: str, title: str, **curve
) -> dict[str, plt.Figure]:
    """The paper's methods in ``<stem>``, the planners added since in ``<stem>_new_planners``
    (each where it has methods)."""
    drawn = {}
    for suffix, panels, heading in (
        ("", figures.paper_panels(summary["method"]), f"{title}: the paper's methods"),
        ("_new_planners", figures.new_panels(summary["method"]), f"{title}: new planners"),
    ):
        if panels:
            drawn[stem + suffix] = figures.curve_panels(
                summary, panels, names, title=heading, **curve
            )
    return drawn


def _image_links(stems: list[str], alt: str) -> str:
    return " ".join(f"![{alt}]({stem}.png)" for stem in stems)


def _comparison_markdown(comparison: pd.DataFrame) -> str:
    """In Markdown one table per measure (rows: methods)."""
    parts = []
    for measure, title in (
        ("SR", "success rate"),
        ("FI", "flowtime increase"),
        ("on goal", "robots on goal"),
    ):
        columns = [c for c in comparison.columns if c.rsplit(" ", 1)[0] == measure]
        table = comparison[columns].rename(columns=lambda c: c.rsplit(" ", 1)[1])
        table.columns.name = None
        parts.append(f"**{title}** by number of robots\n\n" + frame_markdown(table))
    return "\n\n".join(parts)


def comparison_section(inputs: Inputs) -> Section | None:
    """Figs 5-6 and robots on goal on the agents sweep, and the comparison table."""
    summary = inputs.agents_summary
    if summary is None:
        return None
    names = case_labels(inputs.evaluations(inputs.agents_data))
    robots = {"x": "num_agents", "xlabel": "number of robots"}
    drawn = {
        **split_figures(
            summary,
            names,
            "fig5_success_rate",
            f"Fig 5: success rate, 20x20 maps ({inputs.agents_data}, protocol tokf)",
            column="success_rate",
            ylabel="success rate",
            ylim=(-0.02, 1.02),
            **robots,
        ),
        **split_figures(
            summary,
            names,
            "fig6_flowtime_increase",
            "Fig 6: flowtime increase over the expert (successful cases)",
            column="flowtime_increase",
            ylabel="flowtime increase",
            **robots,
        ),
        **split_figures(
            summary,
            names,
            "fig5b_robots_on_goal",
            "Robots on their goal at the end (all cases)",
            column="robots_on_goal",
            ylabel="robots on goal at the end",
            ylim=(-0.02, 1.02),
            **robots,
        ),
    }
    comparison = labelled(results.comparison_table(summary), names)
    markdown = _comparison_markdown(comparison)
    counts = summary.groupby("num_agents")["cases"].max().to_dict()
    return Section(
        "## Comparison (Figs 5-6)\n\n"
        f"Success rate (SR) and flowtime increase (FI, successful cases) on "
        f"`{inputs.agents_data}`: 20x20 maps throughout (a density stress test; Fig 9 uses Li "
        "et al.'s growing maps), 10% obstacles, protocol tokf (strict success within 3 T*), "
        "cases per agent count: "
        + ", ".join(f"{n}: {c}" for n, c in counts.items())
        + '. FI is left blank where a method solved nothing. "on goal": the fraction of '
        "robots standing on their goal when the episode ends (success needs all of them), "
        "over all cases. Each method is named with the execution it ran with; the paper's "
        "methods and the planners added since are drawn apart.\n\n"
        + markdown
        + "\n\n"
        + _image_links(list(drawn), "figure")
        + "\n",
        files={
            "table_comparison.csv": comparison.to_csv(),
            "table_comparison.md": markdown + "\n",
        },
        figures=drawn,
    )


def learning_section(inputs: Inputs) -> Section | None:
    """Each learned planner against the same execution without learning (PIBT's distances as
    the ranking) and against its network alone, per set of cases and number of robots, on
    every evaluation under ``eval_dir`` (:mod:`tokf.report.learning`)."""
    # The communication studies' seeded runs have their own sections (seed means, not runs).
    studies = {study.name for study in COMMUNICATION_STUDIES}
    evaluations = [
        e
        for e in learning.load_evaluations(inputs.eval_dir)
        if e.folder.relative_to(inputs.eval_dir).parts[0] not in studies
    ]
    table, notes = learning.comparison(evaluations)
    if table.empty:
        return None
    return Section(
        "## Learning vs no learning\n\n"
        "Each learned planner beside the same execution fed PIBT's BFS distances instead of "
        "the network's scores (*no learning*: `policy=pibt execution=<the planner's>`; "
        "`no_learning` is that under the best model's execution) and beside its *network "
        "alone* (the same model under argmax and the naive shield, `execution=paper`). "
        "Counterparts are matched by what ran: the same cases, number of robots and "
        "execution. Learned − no learning is paired over the cases both ran (per case, "
        "success minus success; ± its standard error sd/√n); the verdict counts a "
        "difference only beyond twice its standard error. The cost (flowtime, POGEMA's sum "
        "of costs) is compared per case on the cases both solved, as learned / no learning "
        "− 1 (± its standard error; the number of those cases in brackets). Counterparts not "
        'run are under "Not in this report" with their commands. How settings are chosen '
        "without the test episodes: `docs/selection.md`.\n\n" + learning.markdown(table) + "\n",
        files={"learning_vs_no_learning.csv": table.to_csv(index=False)},
        notes=notes,
    )


def claims_section(inputs: Inputs) -> Section | None:
    """The paper's qualitative claims, each checked on every measure we have of it."""
    measures: dict[str, pd.Series] = {}
    if not inputs.zoo_test.empty:
        measures["SR on the test split (10 robots)"] = inputs.zoo_test["SR"]
    summary = inputs.agents_summary
    if summary is not None:
        for column, name in (("success_rate", "mean SR"), ("robots_on_goal", "mean on-goal")):
            table = summary.pivot(index="method", columns="num_agents", values=column)
            counts = f"{table.columns.min()}-{table.columns.max()}"
            measures[f"{name} over {counts} robots"] = table.mean(axis=1)
    lines = claim_lines(measures)
    thetas = inputs.thetas
    if not thetas.empty:
        holds = thetas["end towards"] > thetas["end backwards"]
        values = ", ".join(
            f"{results.method_label(name)}: {towards:.3f} vs {backwards:.3f}"
            for name, towards, backwards in zip(
                thetas["method"], thetas["end towards"], thetas["end backwards"]
            )
        )
        lines.append(
            f"- theta_towards > theta_backwards after training: {verdict(bool(holds.all()))} "
            f"({int(holds.sum())} of {len(holds)} TOKF models; {values})."
        )
    if not lines:
        return None
    return Section(
        "## The paper's claims on our numbers\n\n"
        "Each claim is checked on every measure available; with one training run per model "
        "and tens of cases per robot count, a margin of a few hundredths is noise.\n\n"
        + "\n".join(lines)
        + "\n"
    )


def _fig9(summary: pd.DataFrame, names: dict[str, str], data: str, protocol: str):
    """Fig 9 from one summary: the decrease rate of every learned method (and PIBT)."""
    rates = results.decrease_rate(summary, "num_agents", TRAIN_AGENTS)
    shown = [m for m in rates.index if m in results.LEARNED or m == "pibt"]
    if not shown or TRAIN_AGENTS not in rates.columns:
        return None
    rates = rates.loc[shown, [c for c in rates.columns if c != TRAIN_AGENTS]]
    long = rates.rename_axis(index="method", columns="num_agents").stack().rename("rate")
    drawn = split_figures(
        long.reset_index(),
        names,
        "fig9_decrease_rate",
        f"Fig 9: generalization to more robots ({data}, protocol {protocol})",
        column="rate",
        x="num_agents",
        xlabel="number of robots (trained with 10)",
        ylabel="decrease rate of success rate (%)",
        reference=(PAPER_MAX_DR_AGENTS, "paper's max"),
    )
    tokf_rows = [m for m in rates.index if m.startswith("tokf_sage")]
    worst = rates.loc[tokf_rows].max().max() if tokf_rows else float("nan")
    setting = (
        "Li et al.'s sets and protocol (the paper's): the map grows with the team (20 robots on "
        "28x28 ... 60 on 50x50, 100 on 65x65), success latches when every robot has stood on its "
        "goal, horizon rate x (T* + 1)"
        if protocol == "li"
        else "20x20 maps throughout (a density stress test, not the paper's setting), strict "
        "success within 3 T*"
    )
    success = labelled(
        summary.pivot(index="method", columns="num_agents", values="success_rate"), names
    )
    rates = labelled(rates, names)
    return Section(
        f"## Fig 9: decrease rate at more robots\n\nSet `{data}`, protocol `{protocol}`: "
        f"{setting}. `DR = (SR_10 - SR_N) / SR_10` in %.\n\n"
        + frame_markdown(rates, ".1f")
        + f"\n\nPaper: at most {PAPER_MAX_DR_AGENTS}% for TOKF. Ours: at most "
        f"{worst:.1f}% for TOKF.\n\nThe success rates behind it:\n\n"
        + frame_markdown(success, ".2f")
        + "\n\n"
        + _image_links(list(drawn), "Fig 9")
        + "\n",
        files={
            **table_files(rates, "fig9_decrease_rate", ".1f"),
            **table_files(success, "fig9_success_rate", ".2f"),
        },
        figures=drawn,
    )


def fig9_section(inputs: Inputs) -> Section | None:
    """Fig 9: Li et al.'s sets and protocol where they were evaluated, else the agents sweep."""
    li_cases = inputs.evaluations(inputs.li_data)
    if not li_cases.empty:
        protocol = "li" if (li_cases.get("protocol") == "li").all() else "tokf"
        return _fig9(
            results.by_num_agents(li_cases), case_labels(li_cases), inputs.li_data, protocol
        )
    if inputs.agents_summary is None:
        return None
    section = _fig9(
        inputs.agents_summary,
        case_labels(inputs.evaluations(inputs.agents_data)),
        inputs.agents_data,
        "tokf",
    )
    note = f"Fig 9 on Li's sets: no evaluation under {inputs.eval_dir / inputs.li_data}"
    if section is None:
        return None
    section.notes.insert(0, note)
    return section


def zoo_test_section(inputs: Inputs) -> Section | None:
    """The shipped models' metrics on their own test split (from the cards)."""
    if inputs.zoo_test.empty:
        return None
    cards = results.load_cards(inputs.zoo_dir).values()
    names = results.labels(
        inputs.zoo_test.index,
        {card.get("name"): results.card_execution(card) for card in cards},
    )
    instances = {card.get("test", {}).get("instances") for card in cards} - {None}
    table = labelled(inputs.zoo_test, names)
    return Section(
        "## The shipped models on their test split\n\n"
        f"From the model cards in `{inputs.zoo_dir}` (test set: "
        + ", ".join(f"`{i}`" for i in sorted(instances))
        + "; 10 robots on 20x20, the training distribution), each under the execution its "
        "test ran with. With hundreds of cases, this is the most precise comparison at 10 "
        "robots.\n\n" + frame_markdown(table) + "\n",
        files=table_files(table, "table_zoo_test"),
    )


def table2_section(inputs: Inputs) -> Section | None:
    """Table 2: the decrease rate by map size, beside the paper's."""
    cases = inputs.evaluations(inputs.size_data)
    if cases.empty:
        return None
    rates = results.decrease_rate(results.by_map_size(cases), "height", TRAIN_SIZE)
    rates.columns = [f"{size}x{size}" for size in rates.columns]
    paper = pd.DataFrame(
        [{f"{s}x{s}": v for s, v in PAPER_DR_BY_SIZE.items()}], index=["paper: TOKF (K=3)"]
    )
    table = pd.concat([labelled(rates, case_labels(cases)), paper])
    table = table[sorted(table.columns, key=lambda c: int(c.split("x")[0]))]
    return Section(
        "## Table 2: decrease rate by map size (%)\n\n"
        "Trained on 20x20 with 10 robots; evaluated with 10 robots; DR against 20x20.\n\n"
        + frame_markdown(table, ".2f")
        + "\n",
        files=table_files(table, "table2_decrease_rate_by_size", ".2f"),
    )


def fig7_section(inputs: Inputs) -> Section | None:
    """Fig 7: validation success rate per epoch of GraphSAGE and TOKF (K=3)."""
    curves = {m: inputs.training[m] for m in ("sage_k3", "tokf_sage_k3") if m in inputs.training}
    if not curves:
        return None
    history = pd.concat(
        [
            run["history"].dropna(subset=["val/success_rate"]).assign(method=name)
            for name, run in curves.items()
        ]
    ).assign(epoch=lambda h: h["epoch"] + 1)
    figure = figures.curve_panels(
        history,
        [("validation rollouts", list(curves))],
        results.labels(curves),
        column="val/success_rate",
        x="epoch",
        xlabel="epoch",
        ylabel="validation success rate",
        title="Fig 7: validation success rate per epoch",
    )
    sources = ", ".join(f"`{run['source']}`" for run in curves.values())
    return Section(
        f"## Fig 7\n\nFrom {sources}.\n\n![Fig 7](fig7_validation_success_rate.png)\n",
        figures={"fig7_validation_success_rate": figure},
    )


def _ratio(times: pd.DataFrame, numerator: str, denominator: str) -> str:
    medians = times.set_index("method")["median_epoch_s"]
    if numerator in medians and denominator in medians:
        return f"{medians[numerator] / medians[denominator]:.2f}"
    return "n/a"


def fig8_section(inputs: Inputs) -> Section | None:
    """Fig 8: median wall time per training epoch."""
    times = results.epoch_times(inputs.training)
    if times.empty:
        return None
    names = results.labels(times["method"])
    figure = figures.bar_figure(
        times["method"].tolist(),
        times["median_epoch_s"].tolist(),
        names,
        ylabel="median wall time per epoch (s)",
        title="Fig 8: training time",
    )
    table = labelled(times.set_index("method"), names)
    ratio = _ratio(times, "tokf_sage_k3", "sage_k3")
    paper_ratio = PAPER_TRAIN_HOURS["tokf_sage"] / PAPER_TRAIN_HOURS["sage"]
    return Section(
        "## Fig 8: training time\n\n"
        + frame_markdown(table, ".1f")
        + f"\n\nTOKF/GraphSAGE (K=3) time per epoch: ours {ratio}, paper {paper_ratio:.2f} "
        "(7 h vs 20 h for 100 epochs on an RTX 3090). Both our layers are the same "
        "GraphSAGE computation plus a per-edge weight, so they cost about the same; the "
        "paper's gap is not an algorithmic property we can reproduce.\n\n"
        "![Fig 8](fig8_training_time.png)\n",
        files=table_files(table, "fig8_training_time", ".1f"),
        figures={"fig8_training_time": figure},
    )


def table1_section(inputs: Inputs) -> Section | None:
    """Table 1: theta at init, middle and end of training."""
    if inputs.thetas.empty:
        return None
    table = labelled(inputs.thetas.set_index("method"), results.labels(inputs.thetas["method"]))
    return Section(
        "## Table 1: theta at init, middle and end of training\n\n" + frame_markdown(table) + "\n",
        files=table_files(table, "table1_theta"),
    )


def ablations_section(inputs: Inputs) -> Section | None:
    """The ablation runs' best validation success rates."""
    ablations = results.load_ablations(inputs.runs_dir, inputs.experiment)
    if ablations.empty:
        return None
    table = (
        ablations.assign(run=ablations["ablation"] + " = " + ablations["value"])
        .drop(columns=["ablation", "value"])
        .set_index("run")
    )
    return Section(
        "## Ablations (best validation success rate)\n\n" + frame_markdown(table) + "\n",
        files=table_files(table, "ablations"),
    )


# ----- the studies beyond the paper ----------------------------------------------------------


def seeds_section_of(
    per_seed: pd.DataFrame, sources: list[str], committed: Path | None
) -> Section | None:
    """The seeds section from per-seed rows measured here and the committed table
    (``committed``): a row measured here replaces its committed row."""
    sources = list(sources)
    if committed is not None and Path(committed).is_file():
        shipped = rows_not_in(pd.read_csv(committed), per_seed, ["method", "execution", "seed"])
        if not shipped.empty:
            per_seed = pd.concat([per_seed, shipped], ignore_index=True)
            sources.append(f"the committed table `{committed}`")
    if per_seed.empty:
        return None
    per_seed = per_seed.sort_values(["method", "execution", "seed"], ignore_index=True)
    spread = results.over_seeds(per_seed)

    def spread_of(mean: float, std: float) -> str:
        if pd.isna(mean):
            return "-"
        return f"{mean:.3f}" + (f" ± {std:.3f}" if pd.notna(std) else "")  # one seed: no sd

    def cell(row) -> str:
        success = spread_of(row.success_rate_mean, row.success_rate_std)
        flowtime = spread_of(row.flowtime_increase_mean, row.flowtime_increase_std)
        return f"{success} / {flowtime} ({row.seeds})"

    spread["cell"] = [cell(row) for row in spread.itertuples()]
    table = spread.pivot(index="method", columns="execution", values="cell")
    table = table.loc[results.method_order(table.index)]
    table.index = [results.method_label(m) for m in table.index]
    return Section(
        "## Seeds (`sweeps/seeds.yaml`)\n\n"
        "The paper's models (SPEC §2's observation, naive shield) trained with several seeds; "
        "success rate / flowtime increase, mean ± standard deviation over seeds (number of "
        "seeds), per execution (`conf/execution/` as the seeds were evaluated: `paper` argmax "
        "+ naive, `sampled` sample + naive). A difference counts only beyond twice its "
        f"standard error over seeds. From {' and '.join(sources)}.\n\n"
        + frame_markdown(table, "s")
        + "\n\n"
        + "\n".join(seed_lines(spread))
        + "\n",
        files={
            **table_files(per_seed.set_index("method"), "seeds_per_run"),
            **table_files(table, "seeds", "s"),
        },
    )


def seeds_section(inputs: Inputs) -> Section | None:
    """The paper's comparisons with training seeds (``sweeps/seeds.yaml``, ``seeds_eval``):
    the runs evaluated here join the committed table (the study takes hours, so sessions add
    seeds to it in turn)."""
    cases = inputs.evaluations("seeds")
    per_seed = results.by_seed(cases) if not cases.empty else pd.DataFrame()
    sources = [f"evaluations under `{inputs.eval_dir / 'seeds'}`"] if not per_seed.empty else []
    return seeds_section_of(per_seed, sources, inputs.seeds_csv)


def _by_robots(summary: pd.DataFrame) -> pd.DataFrame:
    """Methods (rows) x robot counts (columns) of "success rate / flowtime increase" cells."""
    summary = summary.assign(
        cell=[
            f"{sr:.2f} / {fi:.3f}" if pd.notna(fi) else f"{sr:.2f} / -"
            for sr, fi in zip(summary["success_rate"], summary["flowtime_increase"])
        ]
    )
    return summary.pivot(index="method", columns="num_agents", values="cell")


def levers_section(inputs: Inputs) -> Section | None:
    """The lever study (``sweeps/levers.yaml``): each planner under each execution, SR and
    flowtime increase per robot count, beside PIBT's distances under each execution (the
    sweep's ``pibt-<execution>``; greedy PIBT from ``agents_data`` where the sweep has none)."""
    cases = inputs.evaluations(inputs.levers_data)
    if cases.empty:
        return None
    baseline = inputs.evaluations(inputs.agents_data)
    if not baseline.empty and "pibt-pibt" not in set(cases["method"]):  # the sweep's own first
        pibt = baseline[(baseline["method"] == "pibt") & baseline["split"].isin(cases["split"])]
        cases = pd.concat([cases, pibt.assign(method="pibt-pibt")], ignore_index=True)
    ran = results.executions(cases)
    table = _by_robots(results.summarize_cases(cases, ["method", "num_agents"]))
    rows = []
    for name in table.index:
        planner, _, preset = name.rpartition("-") if "-" in name else (name, "", "")
        rows.append((results.method_label(planner), ran.get(name) or preset))
    table.index = pd.MultiIndex.from_tuples(rows, names=["planner", "execution"])
    table = table.sort_index().reset_index().set_index("planner")
    table.columns = [str(c) if c == "execution" else f"{c} robots" for c in table.columns]
    return Section(
        "## Levers (`sweeps/levers.yaml`)\n\n"
        f"Each planner under each execution (`conf/execution/`) on `{inputs.agents_data}`'s "
        "20x20 splits: success rate / flowtime increase over the successful cases; PIBT's "
        "distances under each execution (no learning) and each model under `paper` (the "
        "network alone) on the same cases beside them. The training levers (cost-to-go, "
        "DAgger, longer training) are the models (`_ctg`: recipe=ctg).\n\n"
        + frame_markdown(table, "s")
        + "\n",
        files=table_files(table, "levers", "s"),
    )


def selection_section(inputs: Inputs) -> Section | None:
    """Execution parameters chosen on a selection set (``sweeps/execution_select.yaml``)."""
    cases = inputs.evaluations("select")
    if cases.empty:
        return None
    table = labelled(
        _by_robots(results.summarize_cases(cases, ["method", "num_agents"])), case_labels(cases)
    )
    table.columns = [f"{c} robots" for c in table.columns]
    return Section(
        "## Execution parameters, chosen on a selection set (`sweeps/execution_select.yaml`)\n\n"
        "`pibt_unstuck`'s loop length k and temperature T per planner (`<policy>-k<k>-t<T>`), "
        "and whole executions beside them (`<policy>-<execution>`), on `data=mixed`'s "
        "validation splits, maps that no test set shares: success rate / flowtime increase."
        "\n\n" + frame_markdown(table, "s") + "\n",
        files=table_files(table, "execution_select", "s"),
    )


def _crowd_table(inputs: Inputs, eval_data: str, splits: str = "*") -> pd.DataFrame | None:
    """Per split folder of ``<eval_dir>/<eval_data>`` and planner: success rate, flowtime over
    its lower bound, seconds per step and peak memory (``sweeps/scale.yaml``,
    ``sweeps/dense.yaml``), or None without evaluations."""
    rows = []
    pattern = f"{splits}/*/summary.json"
    for summary_path in sorted(Path(inputs.eval_dir, eval_data).glob(pattern)):
        summary = json.loads(summary_path.read_text())
        results_csv = pd.read_csv(summary_path.with_name("results.csv"))
        execution = results.ran_with(results_csv, summary_path)
        rows.append(
            {
                "robots": int(results_csv["num_agents"].iloc[0]),
                "map": f"{results_csv['height'].iloc[0]}x{results_csv['width'].iloc[0]}",
                "method": results.method_label(summary_path.parent.name, execution),
                "cases": summary["cases"],
                "success_rate": summary["success_rate"],
                "flowtime / lower bound": summary.get("flowtime_over_lower_bound"),
                "s / step": summary.get("seconds_per_step"),
                "peak RSS MB": summary.get("peak_rss_mb"),
            }
        )
    if not rows:
        return None
    table = pd.DataFrame(rows).sort_values(["robots", "map", "method"])
    return table.set_index("robots")


def scale_section(inputs: Inputs) -> Section | None:
    """The many-robots table (``sweeps/scale.yaml``): per setting and planner, success rate,
    flowtime over its lower bound, seconds per step and peak memory."""
    table = _crowd_table(inputs, inputs.scale_data)
    if table is None:
        return None
    return Section(
        "## Many robots\n\n"
        f"`tokf-evaluate --config-dir sweeps --config-name scale` on `data={inputs.scale_data}` "
        "(random maps, 10% obstacles; LaCAM plans the horizons, 3x its makespan). Flowtime is "
        "over the sum of shortest-path lengths (the lower bound), successful cases only; "
        "`expert` is LaCAM's own plan; seconds per step of one case; peak RSS of the "
        "evaluating process, imports included.\n\n" + frame_markdown(table, ".3f") + "\n",
        files=table_files(table, "scale", ".3f"),
    )


def dense_section(inputs: Inputs) -> Section | None:
    """The dense-crowds table (``sweeps/dense.yaml``, issue 19): the test splits of
    ``data=dense``, each planner beside the same execution without learning and LaCAM's plan."""
    table = _crowd_table(inputs, inputs.dense_data, splits="test_*")
    if table is None:
        return None
    return Section(
        "## Dense crowds\n\n"
        f"`tokf-evaluate --config-dir sweeps --config-name dense` on `data={inputs.dense_data}`'s "
        "test splits (random maps, 10% obstacles: 500 robots on 50x50, 150 on 32x32; nothing "
        "chosen on them, the valid_* splits choose). Flowtime is over the sum of shortest-path "
        "lengths, successful cases only; `expert` is LaCAM's own plan (centralized); "
        "`no_learning` is the best planner's execution fed PIBT's distances (the paired "
        "differences: \"Learning vs no learning\").\n\n" + frame_markdown(table, ".3f") + "\n",
        files=table_files(table, "dense", ".3f"),
    )


@dataclass(frozen=True)
class CommunicationStudy:
    """One communication study (issue 19 §3): ``sweeps/<name>.yaml`` trains the runs
    ``<name>-<graph>-k<K>-seed<S>``, ``sweeps/<name>_eval.yaml`` evaluates them into
    ``<eval_dir>/<name>``."""

    name: str
    heading: str
    setting: str  # what the families share and where they are measured, in words


DENSE_STUDY = CommunicationStudy(
    "comm_dense",
    "Communication at density",
    "with the same observation (the cost-to-go channel), data (`data=dense_train`, RHCR's "
    "plans), training (from scratch, supervised) and execution, on `data=dense`'s test splits",
)
MAZES_STUDY = CommunicationStudy(
    "comm_mazes",
    "Communication in crowded mazes",
    "with the same observation (the cost-to-go channel), data (`data=maze_crowds_lns`: "
    "LaCAM's plans refined by LNS, 32 and 48 robots in tokf's 20x20 mazes), training (from "
    "scratch, supervised) and execution, on POGEMA's mazes with start/goal seeds other "
    "than the test episodes' (tokf's world, every team size a column)",
)
COMMUNICATION_STUDIES = [DENSE_STUDY, MAZES_STUDY]


def communication_section_of(
    study: CommunicationStudy,
    measured: pd.DataFrame,
    sources: list[str],
    committed: Path | None,
) -> Section | None:
    """A communication study's section from per-run rows measured here
    (:func:`communication.per_run`) and the committed table (``committed``): a row measured
    here replaces its committed row."""
    sources = list(sources)
    rows = None
    if committed is not None and Path(committed).is_file():
        rows = pd.read_csv(committed)
        sources.append(f"the committed table `{committed}`")
    per_run = communication.joined(measured, rows)
    if per_run.empty:
        return None
    per_run = per_run.sort_values(["robots", "family", "seed"], ignore_index=True)
    summary = communication.over_seeds(per_run)
    table = communication.table(summary)
    executions = sorted(summary["execution"].unique())
    under = f" under `{executions[0]}`" if len(executions) == 1 else ""
    variants = "".join(" " + line for line in communication.variant_sentences(per_run["family"]))
    return Section(
        f"## {study.heading}\n\n"
        f"`tokf-train --config-dir sweeps --config-name {study.name}`, then "
        f"`{study.name}_eval`: TOKF-GraphSAGE, GraphSAGE, GNN-GSO and GATv2 (attention; K = 3) "
        f"against CNN-only, {study.setting}{under}.{variants} "
        "Per cell: success rate / flowtime over the lower bound / flowtime against the same "
        "execution without learning (per case, on the cases both solved), mean ± standard "
        "deviation over seeds (number of seeds). A difference counts only beyond twice its "
        f"standard error over seeds. From {' and '.join(sources)}.\n\n"
        + frame_markdown(table, "s")
        + "\n\n"
        + "\n".join(communication.verdict_lines(summary))
        + "\n",
        files={
            **table_files(per_run.set_index("family"), f"{study.name}_per_run"),
            **table_files(table, study.name, "s"),
        },
    )


def study_section(inputs: Inputs, study: CommunicationStudy, counterparts: str) -> Section | None:
    """``study``'s section: each GNN family against CNN-only over training seeds (a family's
    variant, ``communication.VARIANTS``, against the family without it), and each against the
    same execution without learning, its rows in ``<eval_dir>/<counterparts>``
    (:mod:`tokf.report.communication`); the runs evaluated here join the committed rows
    (``inputs.committed_runs``)."""
    committed = inputs.committed_runs(study)
    runs = inputs.evaluations(study.name)
    if runs.empty:
        return communication_section_of(study, pd.DataFrame(), [], committed)
    measured = communication.per_run(runs, inputs.evaluations(counterparts))
    sources = [f"evaluations under `{inputs.eval_dir / study.name}`"]
    return communication_section_of(study, measured, sources, committed)


def communication_section(inputs: Inputs) -> Section | None:
    """Communication at density, in open crowds (``sweeps/comm_dense.yaml``), beside
    sweeps/dense.yaml's no-learning rows."""
    return study_section(inputs, DENSE_STUDY, inputs.dense_data)


def communication_mazes_section(inputs: Inputs) -> Section | None:
    """Communication in crowded mazes (``sweeps/comm_mazes.yaml``), its no-learning row beside
    the runs."""
    return study_section(inputs, MAZES_STUDY, MAZES_STUDY.name)


SUITE_METHOD = re.compile(r"(?P<name>\S+) \((?P<execution>.+)\)")  # "pibt (argmax, pibt)"


TOKF_WORLD = " · tokf world"  # a lifelong suite's run in tokf's world on POGEMA's episodes


def suite_row_label(method: str) -> str:
    """A suite table's ``<policy> (<execution>)`` named as every table names it, the marks after
    it kept (`` · tokf world``, :data:`TOKF_WORLD`; `` · K of N episodes``); the published rows
    as they are."""
    base, dot, marks = method.partition(" · ")
    match = SUITE_METHOD.fullmatch(base)
    if match:
        return results.method_label(match["name"], match["execution"]) + dot + marks
    return results.method_label(base) + dot + marks  # a planner without an execution (rhcr)


def _run_summary(path: Path) -> dict:
    """The ``summary.json`` beside a suite run's ``path`` (``{}`` where there is none)."""
    summary = path.with_name("summary.json")
    return json.loads(summary.read_text()) if summary.is_file() else {}


def _simulator(summary: dict) -> str:
    """The world a suite's run stepped in (runs from before the choice existed: POGEMA)."""
    return summary.get("simulator", "pogema")


def _suite_rows(suite_dir: Path, keep, mark_tokf_world: bool = False) -> pd.DataFrame | None:
    """The ``suite.csv`` rows of a suite folder's runs that ``keep`` keeps, a row per
    (method, team size): ours first, the published rows after; ``mark_tokf_world``: our rows
    of runs in tokf's world named with :data:`TOKF_WORLD`."""
    frames = []
    for path in sorted(suite_dir.glob("*/suite.csv")):
        if not keep(path):
            continue
        frame = pd.read_csv(path)
        ours = ~frame["method"].isin(PUBLISHED_SUITE_ROWS)
        summary = _run_summary(path)
        if mark_tokf_world and _simulator(summary) != "pogema":
            frame.loc[ours, "method"] = frame.loc[ours, "method"] + TOKF_WORLD
        if summary.get("complete") is False:  # a lifelong run stopped or still running
            part = f" · {summary['cases']} of {summary['episodes']} episodes"
            frame.loc[ours, "method"] = frame.loc[ours, "method"] + part
        frames.append(frame)
    if not frames:
        return None
    return pd.concat(frames).drop_duplicates(subset=["method", "num_agents"])


def _suite_tables(
    suite_dirs: list[Path], stem: str, keep, mark_tokf_world: bool = False
) -> tuple[list[str], dict[str, str]]:
    """A table per POGEMA suite folder and measure (a row per method, a column per team size):
    CSR and the sums of costs (MAPF), or throughput (lifelong); ours first, the published rows
    after."""
    tables, files = [], {}
    for suite_dir in suite_dirs:
        rows = _suite_rows(suite_dir, keep, mark_tokf_world)
        if rows is None:
            continue
        lifelong = "throughput" in rows.columns
        measures = [("throughput", ".3f")] if lifelong else [("CSR", ".3f"), ("SoC", ".0f")]
        for metric, floatfmt in measures:
            table = rows.pivot(index="method", columns="num_agents", values=metric)
            ours = [m for m in table.index if m not in PUBLISHED_SUITE_ROWS]
            table = table.loc[ours + [m for m in PUBLISHED_SUITE_ROWS if m in table.index]]
            table.index = [suite_row_label(m) for m in table.index]
            table.index.name = "method"
            name = f"{stem}{suite_dir.name}_{metric.lower()}"
            files.update(table_files(table, name, floatfmt))
            tables.append(
                f"### {suite_dir.name}: {metric}\n\n" + frame_markdown(table, floatfmt) + "\n"
            )
    return tables, files


def _inside_pogema(path: Path) -> bool:
    return _simulator(_run_summary(path)) == "pogema"


def _every_run(path: Path) -> bool:
    return True


def pogema_section(inputs: Inputs) -> Section | None:
    """Every POGEMA MAPF suite evaluated under ``eval_dir``: CSR and SoC per team size, beside
    the published rows of the same episodes. Runs in tokf's world (``suite.simulator=tokf``,
    for choosing settings) are left out: the section is of runs inside POGEMA."""
    lifelong = set(Path(inputs.eval_dir).glob(LIFELONG_SUITES))
    suite_dirs = sorted(set(Path(inputs.eval_dir).glob("pogema_*")) - lifelong)
    tables, files = _suite_tables(suite_dirs, "", _inside_pogema)
    if not tables:
        return None
    return Section(
        "## POGEMA suites (inside POGEMA 1.4.0)\n\n"
        "`tokf-evaluate suite=pogema_*`: POGEMA's public episodes, max_episode_steps 128, soft "
        "collisions; CSR = all agents on target at the end, SoC POGEMA's sum of costs. Methods "
        "are named with their execution; LaCAM, SCRIMP and DCC are the published rows of the "
        "same episodes.\n\n" + "\n".join(tables),
        files=files,
    )


def lifelong_section(inputs: Inputs) -> Section | None:
    """POGEMA's lifelong track (``suite=pogema_lmapf_*``, inside POGEMA, or in tokf's world on
    the same episodes, marked :data:`TOKF_WORLD`): throughput per team size, a table and a
    figure per suite, beside the published rows of the same episodes."""
    suite_dirs = sorted(Path(inputs.eval_dir).glob(LIFELONG_SUITES))
    tables, files = _suite_tables(suite_dirs, "", _every_run, mark_tokf_world=True)
    if not tables:
        return None
    section_figures = {}
    for suite_dir in suite_dirs:
        rows = _suite_rows(suite_dir, _every_run, mark_tokf_world=True)
        if rows is None:
            continue
        ours = [m for m in dict.fromkeys(rows["method"]) if m not in PUBLISHED_SUITE_ROWS]
        published = [m for m in PUBLISHED_SUITE_ROWS if m in set(rows["method"])]
        panels = [(title, names) for title, names in (("tokf", ours), ("published", published))]
        section_figures[f"{suite_dir.name}_throughput"] = figures.curve_panels(
            rows,
            [(title, names) for title, names in panels if names],
            {m: suite_row_label(m) for m in rows["method"]},
            "throughput",
            "num_agents",
            "robots",
            "throughput (goals reached per step)",
            f"{suite_dir.name}: throughput vs robots",
        )
    return Section(
        "## POGEMA lifelong suites (inside POGEMA 1.4.0)\n\n"
        "`tokf-evaluate suite=pogema_lmapf_*`: the LMAPF track's episodes (`on_target='restart'`: "
        "a robot on its target gets the next one at once); throughput = goals reached per "
        "step, POGEMA's `avg_throughput`, mean over the episodes. Rows marked *tokf world* ran "
        "with `suite.simulator=tokf`: the same episodes (POGEMA's starts and target sequences) "
        "in tokf's lifelong world, which moves as POGEMA does. RHCR, Follower, MATS-LP, "
        "ASwitcher, LSwitcher and MAMBA are the published rows of the same episodes.\n\n"
        + "\n".join(tables),
        files=files,
        figures=section_figures,
    )


def lorr_section(inputs: Inputs) -> Section | None:
    """The League of Robot Runners 2023 suite (:mod:`tokf.report.lorr`): the runs under
    ``eval_dir`` with the committed rows."""
    text = lorr.lorr_markdown(lorr.merged_rows(inputs.eval_dir, inputs.lorr_csv), level=2)
    return None if text is None else Section(text)


def pogema_selection_section(inputs: Inputs) -> Section | None:
    """Execution settings tried on POGEMA's held-out seed-1 episodes
    (``sweeps/pogema_select.yaml``)."""
    root = Path(inputs.eval_dir) / "select_pogema"
    tables, files = _suite_tables(sorted(root.glob("pogema_*")), "select_", lambda _: True)
    if not tables:
        return None
    return Section(
        "## Execution settings, chosen on POGEMA's seed-1 episodes "
        "(`sweeps/pogema_select.yaml`)\n\n"
        "The suites' maps with starts and targets of seed 1 (the test runs above and the "
        "published rows are seed 0), in tokf's world (`suite.simulator=tokf`, move for move "
        "as inside POGEMA): CSR and SoC per team size.\n\n" + "\n".join(tables),
        files=files,
    )


def differences_section(inputs: Inputs) -> Section:
    """Why our numbers differ from the paper's, with the facts that say so."""
    epochs = sorted({len(run["history"]) for run in inputs.training.values()})
    trained = (
        f"our models trained {', '.join(map(str, epochs))} epochs"
        if epochs
        else "our models' training is not recorded here"
    )
    return Section(
        "## Where we differ from the paper, and why\n\n"
        "- **Scale of training.** The paper trains 100 epochs on 30,000 cases (`data=paper`); "
        + (
            f"{trained} on the `cpu` dataset (5,000 cases, 1/6 of it) in about 20 minutes each "
            "on 2 CPU cores. Absolute success rates are therefore lower than the paper's; the "
            if inputs.experiment == "cpu"
            else f"{trained} with `experiment={inputs.experiment}`; the "
        )
        + "comparisons between methods, trained identically, are the point of this report. "
        "`make reproduce EXPERIMENT=paper` runs the paper's scale.\n"
        "- **One run per model.** Differences of a few points of success rate between two "
        "models are within the spread of training seeds and of the test set's size (the "
        "binomial standard error at SR 0.3 over 20 cases is 0.10, over 100 cases 0.05).\n"
        "- **Discrete-ORCA** is our implementation of van den Berg et al.'s ORCA with a "
        "discretized velocity (`tokf/rollout/orca.py`); its exact settings in the paper are "
        "not given, so its numbers are an honest ORCA's, not the paper's.\n"
        "- **Training time** is measured on 2 CPU cores with two runs side by side, not on an "
        "RTX 3090; the ratio between methods is what compares.\n"
        "- **Expert.** Cases with more robots are solved by CBS within a node budget and by "
        "ECBS (w = 1.1) beyond it, as Li et al.; flowtime increase is relative to that "
        "reference.\n"
    )


def animation_section(inputs: Inputs) -> Section | None:
    """The rollout ``tokf-animate`` left in the report's folder."""
    if not (inputs.out_dir / "animation.gif").is_file():
        return None
    return Section("## Animation\n\n![a rollout](animation.gif)\n")


# The report in order; each with the line it leaves under "Not in this report" when it has
# nothing to show (formatted with the inputs), or None where its absence needs no word.
SECTIONS: list[tuple[Callable[[Inputs], Section | None], str | None]] = [
    (headline_section, None),
    (comparison_section, "Figs 5, 6: no evaluation under {inputs.eval_dir}/{inputs.agents_data}"),
    (learning_section, "learning vs no learning: no learned planner under {inputs.eval_dir}"),
    (claims_section, None),
    (fig9_section, "Fig 9: no evaluation"),
    (zoo_test_section, None),
    (table2_section, "Table 2: no evaluation under {inputs.eval_dir}/{inputs.size_data}"),
    (fig7_section, "Fig 7: no sage_k3 / tokf_sage_k3 training history"),
    (fig8_section, "Fig 8: no training history with time/epoch_s"),
    (table1_section, "Table 1: no TOKF training history"),
    (
        ablations_section,
        "ablations: no {inputs.experiment}-ablation-* run under {inputs.runs_dir}",
    ),
    (seeds_section, "seeds: no evaluation under {inputs.eval_dir}/seeds (sweeps/seeds)"),
    (communication_section, None),  # the seeds study's question, at density
    (communication_mazes_section, None),
    (levers_section, None),
    (selection_section, None),
    (scale_section, None),
    (dense_section, None),
    (pogema_section, None),
    (lifelong_section, None),
    (lorr_section, None),
    (pogema_selection_section, None),
    (differences_section, None),
    (animation_section, None),
]


def write_section(section: Section, out_dir: Path) -> None:
    """A section's files and figures, each written atomically."""
    for name, text in section.files.items():
        atomic_write_text(out_dir / name, text)
    for stem, figure in section.figures.items():
        figures.save_figure(figure, out_dir, stem)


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
) -> Path:
    """Write every figure and table that the finished runs allow, and the report's README.

    ``seeds_csv``: the seeds study's committed per-run table; ``comm_dir``: the folder of the
    communication studies' (``<study>_per_run.csv``); ``headline_csv`` (and
    ``headline_suites_csv``, what each suite is): the committed headline results, written as
    ``results.md`` beside the README and, with ``docs_dir``, as ``<docs_dir>/results.md``;
    then ``readme``'s generated block gets the summary table (:func:`summary_markdown`).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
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
        seeds_csv=None if seeds_csv is None else Path(seeds_csv),
        comm_dir=None if comm_dir is None else Path(comm_dir),
        headline_csv=None if headline_csv is None else Path(headline_csv),
        headline_suites_csv=None if headline_suites_csv is None else Path(headline_suites_csv),
        lorr_csv=None if lorr_csv is None else Path(lorr_csv),
    )
    if docs_dir is not None and lorr_csv is not None:
        # the League of Robot Runners' runs join the committed rows the pages are made from
        rows = lorr.merged_rows(eval_dir, lorr_csv)
        if not rows.empty:
            lorr.write_rows(rows, lorr_csv)
    sections: list[str] = []
    missing: list[str] = []
    for make, absent in SECTIONS:
        section = make(inputs)
        if section is None:
            if absent is not None:
                missing.append(absent.format(inputs=inputs))
            continue
        write_section(section, out_dir)
        sections.append(section.text)
        missing += section.notes
    if docs_dir is not None:
        page = results_page(inputs)
        if page is None:
            raise ValueError(f"docs_dir={docs_dir}: no headline results ({headline_csv})")
        # Both made before either is written: a README without its block changes nothing.
        filled = None if readme is None else fill_block(readme, summary_markdown(headline_csv))
        Path(docs_dir).mkdir(parents=True, exist_ok=True)
        atomic_write_text(Path(docs_dir) / RESULTS_PAGE, page)
        log.info("headline results -> %s", Path(docs_dir) / RESULTS_PAGE)
        if filled is not None:
            atomic_write_text(readme, filled)
            log.info("summary table -> %s", readme)
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    text = (
        "# tokf report\n\n"
        f"Written by `tokf-report` on {stamp}"
        + (f" on {machine}" if machine else "")
        + ".\n\n"
        + "\n".join(sections)
        + (
            "\n## Not in this report\n\n" + "\n".join(f"- {m}" for m in missing) + "\n"
            if missing
            else ""
        )
    )
    readme = out_dir / "README.md"
    atomic_write_text(readme, text)
    log.info("report -> %s (%d sections, %d missing)", readme, len(sections), len(missing))
    return readme
