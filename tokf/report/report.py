"""``tokf-report``: the paper's figures (PNG + SVG) and tables (CSV + Markdown), and a README
that sets our numbers beside the paper's (SPEC §8) and says where they differ.

Whatever has been run is reported; a figure whose inputs are missing is listed as such, so the
main job (evaluation only) and a full reproduction (training too) share one command.
"""

from __future__ import annotations

import json
import logging
from datetime import UTC, datetime
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on a server
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from tokf.report import results  # noqa: E402
from tokf.report.results import METHODS, label, method_order  # noqa: E402
from tokf.world.grid import atomic_write_text  # noqa: E402

log = logging.getLogger(__name__)

# The seed paper's reported numbers (SPEC §8).
PAPER_MAX_DR_AGENTS = 10.82  # Fig 9: at most, over 20-60 agents (%)
PAPER_DR_BY_SIZE = {10: -0.97, 15: 0.22, 20: 0.0, 25: 1.30, 30: 3.14}  # Table 2 (%)
PAPER_TRAIN_HOURS = {"tokf_sage": 7.0, "sage": 20.0}  # Fig 8: 100 epochs, RTX 3090
TRAIN_AGENTS, TRAIN_SIZE = 10, 20


def _style(name: str) -> dict:
    """Families by colour, K by marker; TOKF solid, the rest dashed (as the paper's legends)."""
    method = METHODS.get(name)
    colours = {
        "reference": "black",
        "gso": "tab:purple",
        "sage": "tab:blue",
        "tokf_sage": "tab:red",
    }
    if method is None:
        return {"color": "grey", "marker": "x", "linestyle": ":"}
    if method.family == "baseline":
        colour = {"orca": "tab:green", "pibt": "tab:orange"}.get(name, "tab:olive")
        return {"color": colour, "marker": "s", "linestyle": "--"}
    marker = {0: "o", 1: "v", 2: "^", 3: "o"}[method.hops]
    line = "-" if method.family == "tokf_sage" else "--"
    alpha = {0: 1.0, 1: 0.45, 2: 0.7, 3: 1.0}[method.hops]
    return {"color": colours[method.family], "marker": marker, "linestyle": line, "alpha": alpha}


def _save(figure: plt.Figure, out_dir: Path, stem: str) -> list[Path]:
    paths = []
    for suffix in (".png", ".svg"):
        path = out_dir / f"{stem}{suffix}"
        tmp = path.with_name(f".{path.stem}.tmp{suffix}")
        figure.savefig(tmp, dpi=150, bbox_inches="tight")
        tmp.replace(path)
        paths.append(path)
    plt.close(figure)
    return paths


def _write_table(table: pd.DataFrame, out_dir: Path, stem: str, floatfmt: str = ".3f") -> str:
    """CSV and Markdown side by side; returns the Markdown for the README."""
    atomic_write_text(out_dir / f"{stem}.csv", table.to_csv())
    markdown = _markdown(table, floatfmt)
    atomic_write_text(out_dir / f"{stem}.md", markdown + "\n")
    return markdown


def _markdown(table: pd.DataFrame, floatfmt: str = ".3f") -> str:
    def cell(value):
        if isinstance(value, float):
            return "" if value != value else f"{value + 0.0:{floatfmt}}"  # NaN blank, no -0.00
        return value

    # Formatted per cell (tabulate would turn a frame's int columns into floats); names left,
    # numbers right.
    return (
        table.astype(object)
        .map(cell)
        .to_markdown(disable_numparse=True, colalign=("left",) + ("right",) * table.shape[1])
    )


def _comparison_markdown(comparison: pd.DataFrame, out_dir: Path) -> str:
    """One CSV with every column; in Markdown one table per measure (rows: methods)."""
    _write_table(comparison, out_dir, "table_comparison")
    parts = []
    for measure, title in (
        ("SR", "success rate"),
        ("FI", "flowtime increase"),
        ("on goal", "robots on goal"),
    ):
        columns = [c for c in comparison.columns if c.rsplit(" ", 1)[0] == measure]
        table = comparison[columns].rename(columns=lambda c: c.rsplit(" ", 1)[1])
        table.columns.name = None
        parts.append(f"**{title}** by number of robots\n\n" + _markdown(table))
    markdown = "\n\n".join(parts)
    atomic_write_text(out_dir / "table_comparison.md", markdown + "\n")
    return markdown


def _curve_figure(summary: pd.DataFrame, column: str, ylabel: str, x: str, xlabel: str):
    figure, axis = plt.subplots(figsize=(6.4, 4.4))
    for name in method_order(summary["method"].unique()):
        rows = summary[summary["method"] == name].sort_values(x)
        if rows[column].notna().any():
            axis.plot(rows[x], rows[column], label=label(name), **_style(name))
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=7, bbox_to_anchor=(1.02, 1), loc="upper left")
    return figure, axis


def _labelled(table: pd.DataFrame) -> pd.DataFrame:
    table = table.copy()
    table.index = [label(name) for name in table.index]
    table.index.name = "method"
    return table


def _fig9_section(summary: pd.DataFrame, out_dir: Path, data: str, protocol: str) -> str | None:
    """Fig 9: the decrease rate of every learned method (and PIBT) at more robots."""
    rates = results.decrease_rate(summary, "num_agents", TRAIN_AGENTS)
    shown = [m for m in rates.index if m in results.LEARNED or m == "pibt"]
    if not shown or TRAIN_AGENTS not in rates.columns:
        return None
    rates = rates.loc[shown, [c for c in rates.columns if c != TRAIN_AGENTS]]
    figure, axis = plt.subplots(figsize=(6.4, 4.4))
    for name in rates.index:
        axis.plot(rates.columns, rates.loc[name], label=label(name), **_style(name))
    axis.axhline(PAPER_MAX_DR_AGENTS, color="grey", linestyle=":", label="paper's max")
    axis.set_xlabel("number of robots (trained with 10)")
    axis.set_ylabel("decrease rate of success rate (%)")
    axis.set_title(f"Fig 9: generalization to more robots ({data}, protocol {protocol})")
    axis.grid(alpha=0.3)
    axis.legend(fontsize=7, bbox_to_anchor=(1.02, 1), loc="upper left")
    _save(figure, out_dir, "fig9_decrease_rate")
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
    rates_sr = summary.pivot(index="method", columns="num_agents", values="success_rate")
    return (
        f"## Fig 9: decrease rate at more robots\n\nSet `{data}`, protocol `{protocol}`: "
        f"{setting}. `DR = (SR_10 - SR_N) / SR_10` in %.\n\n"
        + _write_table(_labelled(rates), out_dir, "fig9_decrease_rate", ".1f")
        + f"\n\nPaper: at most {PAPER_MAX_DR_AGENTS}% for TOKF. Ours: at most "
        f"{worst:.1f}% for TOKF.\n\nThe success rates behind it:\n\n"
        + _write_table(_labelled(rates_sr), out_dir, "fig9_success_rate", ".2f")
        + "\n\n![Fig 9](fig9_decrease_rate.png)\n"
    )


def _simulator(summary: Path) -> str:
    """The world a suite's run stepped in (runs from before the choice existed: POGEMA)."""
    if not summary.is_file():
        return "pogema"
    return json.loads(summary.read_text()).get("simulator", "pogema")


def _suite_tables(suite_dirs: list[Path], out_dir: Path, stem: str, keep) -> list[str]:
    """A CSR table per POGEMA suite folder (a row per method, a column per team size) and,
    beside it, the sums of costs: ours first, the published rows after."""
    tables = []
    for suite_dir in suite_dirs:
        frames = [pd.read_csv(path) for path in sorted(suite_dir.glob("*/suite.csv")) if keep(path)]
        if not frames:
            continue
        rows = pd.concat(frames).drop_duplicates(subset=["method", "num_agents"])
        published = ["LaCAM", "SCRIMP", "DCC", "MAMBA"]
        for metric, floatfmt in (("CSR", ".3f"), ("SoC", ".0f")):
            table = rows.pivot(index="method", columns="num_agents", values=metric)
            ours = [m for m in table.index if m not in published]
            table = table.loc[ours + [m for m in published if m in table.index]]
            name = f"{stem}{suite_dir.name}_{metric.lower()}"
            tables.append(
                f"### {suite_dir.name}: {metric}\n\n"
                + _write_table(table, out_dir, name, floatfmt)
                + "\n"
            )
    return tables


def _pogema_section(eval_dir: str | Path, out_dir: Path) -> str | None:
    """Every POGEMA suite evaluated under ``eval_dir``: CSR and SoC per team size, beside the
    published rows of the same episodes. Runs in tokf's world (``suite.simulator=tokf``, for
    choosing settings) are left out: the section is of runs inside POGEMA."""
    tables = _suite_tables(
        sorted(Path(eval_dir).glob("pogema_*")),
        out_dir,
        "",
        lambda path: _simulator(path.with_name("summary.json")) == "pogema",
    )
    if not tables:
        return None
    return (
        "## POGEMA suites (inside POGEMA 1.4.0)\n\n"
        "`tokf-evaluate suite=pogema_*`: POGEMA's public episodes (`../shared/pogema`), "
        "max_episode_steps 128, soft collisions; CSR = all agents on target at the end, SoC "
        "POGEMA's sum of costs. Methods are named with their execution (action selection, "
        "shield); LaCAM, SCRIMP and DCC are the published rows of the same episodes.\n\n"
        + "\n".join(tables)
    )


def _pogema_selection_section(eval_dir: str | Path, out_dir: Path) -> str | None:
    """Execution settings tried on POGEMA's held-out seed-1 episodes
    (``sweeps/pogema_select.yaml``)."""
    root = Path(eval_dir) / "select_pogema"
    tables = _suite_tables(sorted(root.glob("pogema_*")), out_dir, "select_", lambda _: True)
    if not tables:
        return None
    return (
        "## Execution settings, chosen on POGEMA's seed-1 episodes "
        "(`sweeps/pogema_select.yaml`)\n\n"
        "The suites' maps with starts and targets of seed 1 (the test runs above and the "
        "published rows are seed 0), in tokf's world (`suite.simulator=tokf`, move for move "
        "as inside POGEMA): CSR and SoC per team size.\n\n" + "\n".join(tables)
    )


def _by_robots(summary: pd.DataFrame) -> pd.DataFrame:
    """Methods (rows) x robot counts (columns) of "success rate / flowtime increase" cells."""
    summary = summary.assign(
        cell=[
            f"{sr:.2f} / {fi:.3f}" if pd.notna(fi) else f"{sr:.2f} / -"
            for sr, fi in zip(summary["success_rate"], summary["flowtime_increase"])
        ]
    )
    return summary.pivot(index="method", columns="num_agents", values="cell")


def _selection_section(eval_dir: str | Path, out_dir: Path) -> str | None:
    """Execution parameters chosen on a selection set (``sweeps/execution_select.yaml``)."""
    cases = results.load_evaluations(eval_dir, "select")
    if cases.empty:
        return None
    table = _by_robots(results.summarize_cases(cases, ["method", "num_agents"]))
    table.columns = [f"{c} robots" for c in table.columns]
    return (
        "## Execution parameters, chosen on a selection set (`sweeps/execution_select.yaml`)\n\n"
        "`pibt_unstuck`'s loop length k and temperature T per planner (`<policy>-k<k>-t<T>`), "
        "and whole executions beside them (`<policy>-<execution>`), on `data=mixed`'s "
        "validation splits, maps that no test set shares: success rate / flowtime increase."
        "\n\n" + _write_table(table, out_dir, "execution_select", "s") + "\n"
    )


def _levers_section(
    eval_dir: str | Path, out_dir: Path, levers_data: str, agents_data: str
) -> str | None:
    """The lever study (``sweeps/levers.yaml``): each planner under each execution, SR and
    flowtime increase per robot count, beside greedy PIBT on the same cases."""
    cases = results.load_evaluations(eval_dir, levers_data)
    if cases.empty:
        return None
    baseline = results.load_evaluations(eval_dir, agents_data)
    if not baseline.empty:
        pibt = baseline[(baseline["method"] == "pibt") & baseline["split"].isin(cases["split"])]
        cases = pd.concat([cases, pibt.assign(method="pibt-pibt")], ignore_index=True)
    table = _by_robots(results.summarize_cases(cases, ["method", "num_agents"]))
    split = table.index.str.rsplit("-", n=1)
    table.index = pd.MultiIndex.from_tuples(
        [(parts[0], parts[1] if len(parts) > 1 else "") for parts in split],
        names=["planner", "execution"],
    )
    table = table.sort_index().reset_index().set_index("planner")
    table.columns = [str(c) if c == "execution" else f"{c} robots" for c in table.columns]
    return (
        "## Levers (`sweeps/levers.yaml`)\n\n"
        f"Each planner under each execution (`conf/execution/`) on `{agents_data}`'s 20x20 "
        "splits: success rate / flowtime increase over the successful cases; `pibt` is greedy "
        "PIBT on the same cases. The training levers (cost-to-go, DAgger, longer training) "
        "are the models (`_ctg`: recipe=ctg).\n\n"
        + _write_table(table, out_dir, "levers", "s")
        + "\n"
    )


SHIPPED_SEEDS = "seeds_per_run.csv"  # in the zoo: the seeds study as last measured


def _seeds_section(eval_dir: str | Path, out_dir: Path, zoo_dir: str | Path) -> str | None:
    """The paper's comparisons with training seeds (``sweeps/seeds.yaml``, ``seeds_eval``):
    mean +- standard deviation over seeds, and each claim judged against that spread. The runs
    evaluated here join the table shipped in the zoo (the study takes hours, so sessions add
    seeds to it in turn); a run evaluated here replaces its shipped row."""
    cases = results.load_evaluations(eval_dir, "seeds")
    per_seed = results.by_seed(cases) if not cases.empty else pd.DataFrame()
    sources = [f"evaluations under `{Path(eval_dir) / 'seeds'}`"] if not per_seed.empty else []
    shipped_path = Path(zoo_dir) / SHIPPED_SEEDS
    if shipped_path.is_file():
        shipped = pd.read_csv(shipped_path)
        key = ["method", "execution", "seed"]
        if not per_seed.empty:
            measured = pd.MultiIndex.from_frame(per_seed[key])
            shipped = shipped[~pd.MultiIndex.from_frame(shipped[key]).isin(measured)]
        if not shipped.empty:
            per_seed = pd.concat([per_seed, shipped], ignore_index=True)
            sources.append(f"the shipped table `{shipped_path}`")
    if per_seed.empty:
        return None
    per_seed = per_seed.sort_values(["method", "execution", "seed"], ignore_index=True)
    source = " and ".join(sources)
    spread = results.over_seeds(per_seed)
    _write_table(per_seed.set_index("method"), out_dir, "seeds_per_run")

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
    table.index = [results.label(m) for m in table.index]
    lines = []
    by_key = spread.set_index(["method", "execution"])
    pairs = [(f"tokf_sage_k{k}", f"sage_k{k}", f"TOKF vs GraphSAGE at K={k}") for k in (1, 2, 3)]
    pairs += [
        (f"{model}_k{more}", f"{model}_k{fewer}", f"{name}, K={more} vs K={fewer}")
        for model, name in (("sage", "GraphSAGE"), ("tokf_sage", "TOKF"))
        for more, fewer in ((3, 1), (2, 1), (3, 2))
    ]
    # The paper's first claim: every GNN above CNN-only (Figs 5-6), judged at K=3.
    pairs += [
        (f"{model}_k3", "cnn_only", f"{name} (K=3) vs CNN-only")
        for model, name in (("tokf_sage", "TOKF"), ("sage", "GraphSAGE"), ("gso", "GNN-GSO"))
    ]
    for execution in sorted(spread["execution"].unique()):
        for first, second, claim in pairs:
            if (first, execution) in by_key.index and (second, execution) in by_key.index:
                verdict = _seed_verdict(
                    by_key.loc[(first, execution)], by_key.loc[(second, execution)]
                )
                lines.append(f"- {execution}: {claim}: {verdict}")
    return (
        "## Seeds (`sweeps/seeds.yaml`)\n\n"
        "The paper's models (SPEC §2's observation, naive shield) trained with several seeds; "
        "success rate / flowtime increase, mean ± standard deviation over seeds (number of "
        "seeds), per execution. A difference counts only beyond twice its standard error "
        f"over seeds. From {source}.\n\n"
        + _write_table(table, out_dir, "seeds", "s")
        + "\n\n"
        + "\n".join(lines)
        + "\n"
    )


def _seed_verdict(first: pd.Series, second: pd.Series) -> str:
    """Success-rate difference of two methods' seed means, judged against its standard error."""
    difference = first["success_rate_mean"] - second["success_rate_mean"]
    variance = sum(
        (row["success_rate_std"] if pd.notna(row["success_rate_std"]) else 0.0) ** 2 / row["seeds"]
        for row in (first, second)
    )
    error = variance**0.5
    if first["seeds"] < 2 or second["seeds"] < 2:
        verdict = "one seed: no spread to judge by"
    elif difference > 2 * error:
        verdict = "higher"
    elif difference < -2 * error:
        verdict = "lower"
    else:
        verdict = "within seed noise"
    return f"{verdict} (success rate {difference:+.3f}, standard error {error:.3f})"


def _scale_section(eval_dir: str | Path, out_dir: Path, scale_data: str) -> str | None:
    """The many-robots table (``sweeps/scale.yaml``): per setting and planner, success rate,
    flowtime over its lower bound, seconds per step and peak memory."""
    rows = []
    for summary_path in sorted(Path(eval_dir, scale_data).glob("*/*/summary.json")):
        summary = json.loads(summary_path.read_text())
        results_csv = pd.read_csv(summary_path.with_name("results.csv"))
        rows.append(
            {
                "setting": summary_path.parent.parent.name,
                "robots": int(results_csv["num_agents"].iloc[0]),
                "map": f"{results_csv['height'].iloc[0]}x{results_csv['width'].iloc[0]}",
                "method": summary_path.parent.name,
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
    table = table.drop(columns="setting").set_index("robots")
    return (
        "## Many robots\n\n"
        f"`tokf-evaluate --config-dir sweeps --config-name scale` on `data={scale_data}` "
        "(random maps, 10% obstacles; LaCAM plans the horizons, 3x its makespan). Flowtime is "
        "over the sum of shortest-path lengths (the lower bound), successful cases only; "
        "`expert` is LaCAM's own plan; seconds per step of one case; peak RSS of the "
        "evaluating process, imports included.\n\n"
        + _write_table(table, out_dir, "scale", ".3f")
        + "\n"
    )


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
) -> Path:
    """Write every figure and table that the finished runs allow, and the report's README."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    sections: list[str] = []
    missing: list[str] = []

    # Figs 5, 6 and 9 and the comparison table: the agents sweep.
    agents_cases = results.load_evaluations(eval_dir, agents_data)
    if agents_cases.empty:
        missing.append(f"Figs 5, 6: no evaluation under {Path(eval_dir) / agents_data}")
    else:
        summary = results.by_num_agents(agents_cases)
        figure, axis = _curve_figure(
            summary, "success_rate", "success rate", "num_agents", "number of robots"
        )
        axis.set_ylim(-0.02, 1.02)
        axis.set_title(f"Fig 5: success rate, 20x20 maps ({agents_data}, protocol tokf)")
        _save(figure, out_dir, "fig5_success_rate")
        figure, axis = _curve_figure(
            summary, "flowtime_increase", "flowtime increase", "num_agents", "number of robots"
        )
        axis.set_title("Fig 6: flowtime increase over the expert (successful cases)")
        _save(figure, out_dir, "fig6_flowtime_increase")
        figure, axis = _curve_figure(
            summary, "robots_on_goal", "robots on goal at the end", "num_agents", "number of robots"
        )
        axis.set_ylim(-0.02, 1.02)
        axis.set_title("Robots on their goal at the end (all cases)")
        _save(figure, out_dir, "fig5b_robots_on_goal")
        comparison = _labelled(results.comparison_table(summary))
        counts = summary.groupby("num_agents")["cases"].max().to_dict()
        sections.append(
            "## Comparison (Figs 5-6)\n\n"
            f"Success rate (SR) and flowtime increase (FI, successful cases) on `{agents_data}`: "
            "20x20 maps throughout (a density stress test; Fig 9 uses Li et al.'s growing "
            "maps), 10% obstacles, protocol tokf (strict success within 3 T*), cases per agent "
            "count: "
            + ", ".join(f"{n}: {c}" for n, c in counts.items())
            + '. FI is left blank where a method solved nothing. "on goal": the fraction of '
            "robots standing on their goal when the episode ends (success needs all of them), "
            "over all cases.\n\n"
            + _comparison_markdown(comparison, out_dir)
            + "\n\n![Fig 5](fig5_success_rate.png) ![Fig 6](fig6_flowtime_increase.png) "
            "![robots on goal](fig5b_robots_on_goal.png)\n"
        )

    # Fig 9: Li et al.'s sets and protocol where they were evaluated, else the agents sweep.
    li_cases = results.load_evaluations(eval_dir, li_data)
    if not li_cases.empty:
        protocol = "li" if (li_cases.get("protocol") == "li").all() else "tokf"
        section = _fig9_section(results.by_num_agents(li_cases), out_dir, li_data, protocol)
    elif not agents_cases.empty:
        missing.append(f"Fig 9 on Li's sets: no evaluation under {Path(eval_dir) / li_data}")
        section = _fig9_section(summary, out_dir, agents_data, "tokf")
    else:
        section = None
        missing.append("Fig 9: no evaluation")
    if section:
        sections.append(section)
    zoo_test = results.zoo_test_table(zoo_dir)
    if not zoo_test.empty:
        instances = {
            card.get("test", {}).get("instances") for card in results.load_cards(zoo_dir).values()
        } - {None}
        sections.append(
            "## The shipped models on their test split\n\n"
            f"From the model cards in `{zoo_dir}` (test set: "
            + ", ".join(f"`{i}`" for i in sorted(instances))
            + "; 10 robots on 20x20, the training distribution). With hundreds of cases, this "
            "is the most precise comparison at 10 robots.\n\n"
            + _write_table(_labelled(zoo_test), out_dir, "table_zoo_test")
            + "\n"
        )

    agents_summary = None if agents_cases.empty else summary

    # Table 2: map sizes.
    size_cases = results.load_evaluations(eval_dir, size_data)
    if size_cases.empty:
        missing.append(f"Table 2: no evaluation under {Path(eval_dir) / size_data}")
    else:
        rates = results.decrease_rate(results.by_map_size(size_cases), "height", TRAIN_SIZE)
        rates.columns = [f"{size}x{size}" for size in rates.columns]
        paper = pd.DataFrame(
            [{f"{s}x{s}": v for s, v in PAPER_DR_BY_SIZE.items()}], index=["paper: TOKF (K=3)"]
        )
        table = pd.concat([_labelled(rates), paper])
        table = table[sorted(table.columns, key=lambda c: int(c.split("x")[0]))]
        sections.append(
            "## Table 2: decrease rate by map size (%)\n\n"
            "Trained on 20x20 with 10 robots; evaluated with 10 robots; DR against 20x20.\n\n"
            + _write_table(table, out_dir, "table2_decrease_rate_by_size", ".2f")
            + "\n"
        )

    # Figs 7, 8 and Table 1: training.
    training = results.load_training(runs_dir, zoo_dir, experiment)
    curves = {m: training[m] for m in ("sage_k3", "tokf_sage_k3") if m in training}
    if curves:
        figure, axis = plt.subplots(figsize=(6.4, 4.4))
        for name, run in curves.items():
            history = run["history"].dropna(subset=["val/success_rate"])
            axis.plot(
                history["epoch"] + 1, history["val/success_rate"], label=label(name), **_style(name)
            )
        axis.set_xlabel("epoch")
        axis.set_ylabel("validation success rate")
        axis.set_title("Fig 7: validation success rate per epoch")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
        _save(figure, out_dir, "fig7_validation_success_rate")
        sources = ", ".join(f"`{run['source']}`" for run in curves.values())
        sections.append(
            f"## Fig 7\n\nFrom {sources}.\n\n![Fig 7](fig7_validation_success_rate.png)\n"
        )
    else:
        missing.append("Fig 7: no sage_k3 / tokf_sage_k3 training history")
    times = results.epoch_times(training)
    if not times.empty:
        figure, axis = plt.subplots(figsize=(6.4, 4.0))
        axis.bar(
            [label(m) for m in times["method"]],
            times["median_epoch_s"],
            color=[_style(m)["color"] for m in times["method"]],
        )
        axis.set_ylabel("median wall time per epoch (s)")
        axis.set_title("Fig 8: training time")
        axis.tick_params(axis="x", rotation=60, labelsize=7)
        _save(figure, out_dir, "fig8_training_time")
        table = _labelled(times.set_index("method"))
        ratio = _ratio(times, "tokf_sage_k3", "sage_k3")
        paper_ratio = PAPER_TRAIN_HOURS["tokf_sage"] / PAPER_TRAIN_HOURS["sage"]
        sections.append(
            "## Fig 8: training time\n\n"
            + _write_table(table, out_dir, "fig8_training_time", ".1f")
            + f"\n\nTOKF/GraphSAGE (K=3) time per epoch: ours {ratio}, paper {paper_ratio:.2f} "
            "(7 h vs 20 h for 100 epochs on an RTX 3090). Both our layers are the same "
            "GraphSAGE computation plus a per-edge weight, so they cost about the same; the "
            "paper's gap is not an algorithmic property we can reproduce.\n\n"
            "![Fig 8](fig8_training_time.png)\n"
        )
    else:
        missing.append("Fig 8: no training history with time/epoch_s")
    thetas = results.theta_table(training)
    if not thetas.empty:
        table = _labelled(thetas.set_index("method"))
        sections.append(
            "## Table 1: theta at init, middle and end of training\n\n"
            + _write_table(table, out_dir, "table1_theta")
            + "\n"
        )
    else:
        missing.append("Table 1: no TOKF training history")
    claims = _claims(agents_summary, zoo_test, thetas)
    if claims:
        sections.insert(1 if agents_summary is not None else 0, claims)
    ablations = results.load_ablations(runs_dir, experiment)
    if not ablations.empty:
        sections.append(
            "## Ablations (best validation success rate)\n\n"
            + _write_table(
                ablations.assign(run=ablations["ablation"] + " = " + ablations["value"])
                .drop(columns=["ablation", "value"])
                .set_index("run"),
                out_dir,
                "ablations",
            )
            + "\n"
        )
    else:
        missing.append(f"ablations: no {experiment}-ablation-* run under {runs_dir}")

    seeds = _seeds_section(eval_dir, out_dir, zoo_dir)
    if seeds:
        sections.append(seeds)
    else:
        missing.append(f"seeds: no evaluation under {Path(eval_dir) / 'seeds'} (sweeps/seeds)")
    levers = _levers_section(eval_dir, out_dir, "levers", agents_data)
    if levers:
        sections.append(levers)
    selection = _selection_section(eval_dir, out_dir)
    if selection:
        sections.append(selection)
    scale = _scale_section(eval_dir, out_dir, scale_data)
    if scale:
        sections.append(scale)
    pogema = _pogema_section(eval_dir, out_dir)
    if pogema:
        sections.append(pogema)
    pogema_selection = _pogema_selection_section(eval_dir, out_dir)
    if pogema_selection:
        sections.append(pogema_selection)
    sections.append(_differences(training, experiment))
    if (out_dir / "animation.gif").is_file():
        sections.append("## Animation\n\n![a rollout](animation.gif)\n")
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


def _differences(training: dict[str, dict], experiment: str) -> str:
    """Why our numbers differ from the paper's, with the facts that say so."""
    epochs = sorted({len(run["history"]) for run in training.values()})
    trained = (
        f"our models trained {', '.join(map(str, epochs))} epochs"
        if epochs
        else "our models' training is not recorded here"
    )
    return (
        "## Where we differ from the paper, and why\n\n"
        "- **Scale of training.** The paper trains 100 epochs on 30,000 cases (`data=paper`); "
        + (
            f"{trained} on the `cpu` dataset (5,000 cases, 1/6 of it) in about 20 minutes each "
            "on 2 CPU cores. Absolute success rates are therefore lower than the paper's; the "
            if experiment == "cpu"
            else f"{trained} with `experiment={experiment}`; the "
        )
        + "comparisons between methods, trained identically, are the point of this report. "
        "`make reproduce EXPERIMENT=paper` runs the paper's scale.\n"
        "- **One run per model.** Differences of a few points of success rate between two "
        "models are within the spread of training seeds and of the test set's size (the "
        "binomial standard error at SR 0.3 over 20 cases is 0.10, over 100 cases 0.05).\n"
        "- **Discrete-ORCA** is our implementation of van den Berg et al.'s ORCA with a "
        'discretized velocity (README, "Discrete-ORCA"); its exact settings in the paper are '
        "not given, so its numbers are an honest ORCA's, not the paper's.\n"
        "- **Training time** is measured on 2 CPU cores with two runs side by side, not on an "
        "RTX 3090; the ratio between methods is what compares.\n"
        "- **Expert.** Cases with more robots are solved by CBS within a node budget and by "
        "ECBS (w = 1.1) beyond it, as Li et al.; flowtime increase is relative to that "
        "reference.\n"
    )


def _ratio(times: pd.DataFrame, numerator: str, denominator: str) -> str:
    medians = times.set_index("method")["median_epoch_s"]
    if numerator in medians and denominator in medians:
        return f"{medians[numerator] / medians[denominator]:.2f}"
    return "n/a"


def _verdict(holds: bool) -> str:
    return "**holds**" if holds else "**does not hold**"


def _claims(summary: pd.DataFrame | None, zoo_test: pd.DataFrame, thetas: pd.DataFrame) -> str:
    """The paper's qualitative claims, each checked on every measure we have of it."""
    measures: dict[str, pd.Series] = {}
    if not zoo_test.empty:
        measures["SR on the test split (10 robots)"] = zoo_test["SR"]
    if summary is not None:
        for column, name in (("success_rate", "mean SR"), ("robots_on_goal", "mean on-goal")):
            table = summary.pivot(index="method", columns="num_agents", values=column)
            counts = f"{table.columns.min()}-{table.columns.max()}"
            measures[f"{name} over {counts} robots"] = table.mean(axis=1)
    lines = []
    for claim, check in _CLAIMS:
        verdicts = [
            f"{measure}: {verdict}"
            for measure, scores in measures.items()
            if (verdict := check(scores)) is not None
        ]
        if verdicts:
            lines.append(f"- {claim}: " + "; ".join(verdicts) + ".")
    if not thetas.empty:
        holds = thetas["end towards"] > thetas["end backwards"]
        values = ", ".join(
            f"{label(name)}: {towards:.3f} vs {backwards:.3f}"
            for name, towards, backwards in zip(
                thetas["method"], thetas["end towards"], thetas["end backwards"]
            )
        )
        lines.append(
            f"- theta_towards > theta_backwards after training: {_verdict(bool(holds.all()))} "
            f"({int(holds.sum())} of {len(holds)} TOKF models; {values})."
        )
    if not lines:
        return ""
    return (
        "## The paper's claims on our numbers\n\n"
        "Each claim is checked on every measure available; with one training run per model "
        "and tens of cases per robot count, a margin of a few hundredths is noise.\n\n"
        + "\n".join(lines)
        + "\n"
    )


def _beats(baseline: str):
    def check(scores: pd.Series) -> str | None:
        gnns = [m for m in scores.index if METHODS.get(m) and METHODS[m].hops > 0]
        if baseline not in scores or not gnns:
            return None
        margins = scores[gnns] - scores[baseline]
        return (
            f"{_verdict(bool((margins > 0).all()))} (margins {margins.min():+.3f} to "
            f"{margins.max():+.3f})"
        )

    return check


def _tokf_at_least_sage(hops: int):
    def check(scores: pd.Series) -> str | None:
        tokf, sage = f"tokf_sage_k{hops}", f"sage_k{hops}"
        if tokf not in scores or sage not in scores:
            return None
        holds = scores[tokf] >= scores[sage]
        return f"{_verdict(holds)} ({scores[tokf]:.3f} vs {scores[sage]:.3f})"

    return check


def _rising_with_k(family: str):
    def check(scores: pd.Series) -> str | None:
        names = [f"{family}_k{k}" for k in (1, 2, 3) if f"{family}_k{k}" in scores]
        if len(names) < 2:
            return None
        values = [scores[n] for n in names]
        rising = all(b >= a for a, b in zip(values, values[1:]))
        return f"{_verdict(rising)} (" + ", ".join(f"{v:.3f}" for v in values) + ")"

    return check


_CLAIMS = [
    ("GNNs beat discrete-ORCA", _beats("orca")),
    ("GNNs beat CNN-only", _beats("cnn_only")),
    *[(f"TOKF >= GraphSAGE at K={k}", _tokf_at_least_sage(k)) for k in (1, 2, 3)],
    ("SR rises with K for GraphSAGE (K=1, 2, 3)", _rising_with_k("sage")),
    ("SR rises with K for TOKF-GraphSAGE (K=1, 2, 3)", _rising_with_k("tokf_sage")),
]
