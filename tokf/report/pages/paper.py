"""The paper's reproduction page (``paper.md``): Figs 5-9, Tables 1-2, the paper's claims
on our numbers, the shipped models on their test split, the ablations, and where we differ."""

from __future__ import annotations

import logging

import matplotlib.pyplot as plt
import pandas as pd

from tokf.report import figures, results
from tokf.report.claims import claim_lines, verdict
from tokf.report.pages import Inputs, Page, Section, case_labels, image_links, labelled
from tokf.report.tables import frame_markdown, table_files

log = logging.getLogger(__name__)

# The seed paper's reported numbers (SPEC §8).
PAPER_MAX_DR_AGENTS = 10.82  # Fig 9: at most, over 20-60 agents (%)


PAPER_DR_BY_SIZE = {10: -0.97, 15: 0.22, 20: 0.0, 25: 1.30, 30: 3.14}  # Table 2 (%)


PAPER_TRAIN_HOURS = {"tokf_sage": 7.0, "sage": 20.0}  # Fig 8: 100 epochs, RTX 3090
TRAIN_AGENTS, TRAIN_SIZE = 10, 20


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


def _comparison_markdown(comparison: pd.DataFrame) -> str:
    """In Markdown one table per measure (rows: methods)."""
    parts = []
    for measure, title in (
        ("SR", "success rate"),
        ("FI", "flowtime increase"),
        ("FI opt", "flowtime increase over the references proved optimal"),
        ("on goal", "robots on goal"),
    ):
        columns = [c for c in comparison.columns if c.rsplit(" ", 1)[0] == measure]
        table = comparison[columns].rename(columns=lambda c: c.rsplit(" ", 1)[1])
        table.columns.name = None
        parts.append(f"**{title}** by number of robots\n\n" + frame_markdown(table))
    return "\n\n".join(parts)


def reference_share(summary: pd.DataFrame) -> str:
    """What the flowtime references are: the share proved optimal (CBS's, or meeting a proved
    lower bound), the rest bounded-suboptimal (ECBS, LaCAM + LNS: ``reference_bound``)."""
    per_n = summary.groupby("num_agents")[["reference_optimal_share", "cases"]].max()
    share, cases = per_n["reference_optimal_share"], per_n["cases"]
    if share.isna().all():
        return "references: optimality not recorded"
    overall = float((share * cases).sum() / cases[share.notna()].sum())
    return f"references: {overall:.0%} proved optimal, the rest bounded-suboptimal"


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
            "Fig 6: flowtime increase over the expert (successful cases; "
            f"{reference_share(summary)})",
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
        + f". Flowtime {reference_share(summary)}: FI is over every reference, FI opt over "
        "those proved optimal alone (a bounded reference understates an increase by up to its "
        "bound, `reference_bound` in results.csv). FI is left blank where a method solved "
        'nothing. "on goal": the fraction of robots standing on their goal when the episode '
        "ends (success needs all of them), over all cases. Each method is named with the "
        "execution it ran with; the paper's methods and the planners added since are drawn "
        "apart.\n\n" + markdown + "\n\n" + image_links(list(drawn), "figure") + "\n",
        files={
            "table_comparison.csv": comparison.to_csv(),
            "table_comparison.md": markdown + "\n",
        },
        figures=drawn,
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
        + image_links(list(drawn), "Fig 9")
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


PAGE = Page(
    "paper.md",
    "The paper's reproduction",
    "Figs 5-9 and Tables 1-2 beside the paper's numbers, its claims judged on ours, the shipped "
    "models on their test split, training time, the ablations, and where we differ",
    (
        (
            comparison_section,
            "Figs 5, 6: no evaluation under {inputs.eval_dir}/{inputs.agents_data}",
        ),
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
        (differences_section, None),
    ),
)
