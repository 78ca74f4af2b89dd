"""The front page (the report's ``README.md``, ``docs/results.md``): for each benchmark one
figure and a verdict of a few sentences generated from the numbers, with their standard errors
where the data has them.

The blocks: POGEMA one-shot (CSR by team size: the best learned planner under its execution,
the same execution without learning, greedy PIBT, and the published LaCAM, SCRIMP and
MAPF-GPT-DDG), POGEMA lifelong (throughput: the best decentralized planner, the same execution
without learning, PIBT, tokf's RHCR, the published RHCR and Follower), dense crowds, the League
of Robot Runners 2023, and the paper's reproduction (Fig 5: its eight models, ORCA, the
expert). POGEMA's blocks read the committed headline rows; the others read the runs under
``eval_dir`` or, where there are none, their committed rows.

Standard errors: a success rate's is the binomial one, ``sqrt(p (1 - p) / n)`` over the
suite's episodes (``headline_suites.csv``'s ``episodes``), unless a row gives its own
(``stderr``); a difference's combines both, unpaired (an upper bound on the paired one).
A difference counts only beyond twice its standard error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from tokf.io import markdown_table
from tokf.report import figures, lorr, results
from tokf.report.headline import MEASURED, load_headline, load_suites
from tokf.report.pages import Inputs, Section, image_links
from tokf.report.pages.suites import crowd_rows

ONE_SHOT_SUITES = ("pogema_random", "pogema_mazes")
LIFELONG_SUITES = ("pogema_lmapf_random", "pogema_lmapf_mazes", "pogema_lmapf_warehouse_marks")
PUBLISHED_ONE_SHOT = ("MAPF-GPT-DDG", "SCRIMP", "LaCAM")  # LaCAM: centralized, the ceiling
PUBLISHED_LIFELONG = ("RHCR", "Follower")
WITHOUT_LEARNING = ("no_learning", "pibt")  # PIBT's distances as the ranking
GREEDY_PIBT = ("pibt", "argmax, pibt")
TOKF_RHCR = ("rhcr", "")
CENTRALIZED = ("rhcr", "expert", "lacam")  # planners (and their variants) of every robot at once
BEYOND = 2.0  # a difference counts beyond this many standard errors


@dataclass(frozen=True)
class Series:
    """One planner's numbers on one suite by team size, with their standard errors (NaN where
    unknown)."""

    method: str
    execution: str
    values: pd.Series
    errors: pd.Series
    measured: bool = False  # tokf's own row (else a published one)

    @property
    def key(self) -> str:
        return f"{self.method} ({self.execution})" if self.execution else self.method

    @property
    def label(self) -> str:
        return results.method_label(self.method, self.execution)

    def at(self, num_agents: int) -> tuple[float, float]:
        if num_agents not in self.values.index:
            return math.nan, math.nan
        return float(self.values[num_agents]), float(self.errors[num_agents])


def _episodes(suites: dict[str, dict], suite: str) -> float:
    value = suites.get(suite, {}).get("episodes", "")
    return float(value) if value else math.nan


def suite_series(rows: pd.DataFrame, suite: str, episodes: float) -> dict[tuple, Series]:
    """Every planner of one suite of the headline rows, in the file's order, keyed by
    ``(method, execution)``."""
    rows = rows[rows["suite"] == suite]
    found = {}
    for (method, execution), group in rows.groupby(["method", "execution"], sort=False):
        group = group.assign(n=group["num_agents"].astype(int)).drop_duplicates("n", keep="last")
        values = pd.Series(group["value"].astype(float).to_numpy(), index=group["n"])
        given = group["stderr"] if "stderr" in group else pd.Series([""] * len(group))
        errors = pd.Series(pd.to_numeric(given, errors="coerce").to_numpy(), index=group["n"])
        if group["metric"].iloc[0] in ("CSR", "SR"):
            binomial = (values * (1 - values) / episodes) ** 0.5
            errors = errors.fillna(binomial)
        measured = group["source"].iloc[0] == MEASURED
        found[(method, execution)] = Series(method, execution, values, errors, measured)
    return found


def _centralized(method: str) -> bool:
    return method.split("-", 1)[0].lower() in CENTRALIZED


def learned_decentralized(series: Series) -> bool:
    """A planner that learned something and decides from each robot's window and what its
    communication component tells it (not PIBT's distances, not a planner of every robot at
    once, not one reading global traffic prices)."""
    return (
        series.method not in WITHOUT_LEARNING
        and not _centralized(series.method)
        and not guided(series)
    )


def guided(series: Series) -> bool:
    """A planner ranking by distances under global traffic prices (``traffic_weight``, neither
    ``traffic_local`` nor a ``traffic_window`` alone; a window's ``traffic_blocks`` read the
    floor's counts): its robots decide each for itself, from prices that read every robot's
    cell and step."""
    words = series.execution.split(", ")
    return any(
        w.startswith("traffic x")
        and not w.endswith(" local")
        and (" window " not in w or " blocks " in w)
        for w in words
    )


def best_of(
    by_suite: dict[str, dict[tuple, Series]], keep, everywhere: bool = True
) -> dict[str, Series]:
    """Per suite, the measured planner ``keep`` keeps with the highest mean over team sizes;
    ``everywhere``: one planner for every suite (the best mean over them, among those measured
    on all), else each suite's own. On a tie, the later row (the newer measurement)."""
    candidates = {
        suite: {k: s for k, s in series.items() if s.measured and keep(s)}
        for suite, series in by_suite.items()
    }
    if everywhere:
        common = set.intersection(*(set(c) for c in candidates.values())) if candidates else set()
        order = [k for k in next(iter(candidates.values()), {}) if k in common]
        if not order:
            return {}
        score = {k: sum(candidates[s][k].values.mean() for s in candidates) for k in order}
        best = max(reversed(order), key=lambda k: score[k])
        return {suite: candidates[suite][best] for suite in candidates}
    chosen = {}
    for suite, series in candidates.items():
        if series:
            keys = list(series)
            chosen[suite] = series[max(reversed(keys), key=lambda k: series[k].values.mean())]
    return chosen


def without_learning(series: dict[tuple, Series], learned: Series) -> Series | None:
    """The same execution fed PIBT's distances (``no_learning``, or ``pibt`` under it); a
    distance bias on PIBT's own ranking, its distances, changes nothing, so it is dropped."""
    execution = ", ".join(
        part for part in learned.execution.split(", ") if not part.startswith("distance x")
    )
    for method in WITHOUT_LEARNING:
        for key in ((method, learned.execution), (method, execution)):
            if key in series:
                return series[key]
    return None


def number(value: float, error: float = math.nan, digits: int = 3) -> str:
    """``0.812 ± 0.035`` (the error where known)."""
    if math.isnan(value):
        return "-"
    return f"{value:.{digits}f}" + ("" if math.isnan(error) else f" ± {error:.{digits}f}")


def difference(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    """``a - b`` and its (unpaired) standard error."""
    return a[0] - b[0], math.hypot(a[1], b[1])


def judged(diff: tuple[float, float]) -> str:
    """``+0.008 ± 0.011, within noise`` / ``beyond 2 SE``."""
    value, error = diff
    if math.isnan(error):
        return f"{value:+.3f}"
    word = "beyond 2 SE" if abs(value) > BEYOND * error else "within noise"
    return f"{value:+.3f} ± {error:.3f}, {word}"


def tally(pairs: list[tuple[str, tuple[float, float]]]) -> str:
    """Where a difference is beyond two standard errors above zero, where below, and at how
    many points within noise."""
    known = [(where, v, e) for where, (v, e) in pairs if not math.isnan(e)]
    if not known:
        higher = sum(v > 0 for _, (v, _) in pairs)
        return (
            f"higher at {higher} of {len(pairs)} points (the data has no standard errors for "
            "these means)"
        )
    above = [where for where, v, e in known if v > BEYOND * e]
    below = [where for where, v, e in known if v < -BEYOND * e]
    within = len(known) - len(above) - len(below)
    parts = [f"above beyond 2 SE at {', '.join(above)}"] if above else []
    parts += [f"below beyond 2 SE at {', '.join(below)}"] if below else []
    if within:
        parts.append(f"within noise at {'all' if within == len(known) else within} of {len(known)}")
    return "; ".join(parts) + " (unpaired: a paired difference, on the pages, is tighter)"


def series_figure(
    by_suite: dict[str, list[Series]], titles: dict[str, str], ylabel: str, title: str
) -> plt.Figure:
    """A panel per suite, its series by team size, each planner in one style throughout; one
    legend."""
    labels = list(dict.fromkeys(s.label for series in by_suite.values() for s in series))
    styles = figures.panel_styles(labels)
    columns = min(len(by_suite), 3)
    figure, axes = plt.subplots(
        1, columns, figsize=(5.2 * columns, 3.9), squeeze=False, layout="constrained"
    )
    entries: dict[str, object] = {}
    for axis, (suite, series) in zip(axes[0], by_suite.items()):
        for one in series:
            (line,) = axis.plot(one.values.index, one.values.to_numpy(), **styles[one.label])
            entries.setdefault(one.label, line)
        axis.set_title(titles.get(suite, suite), fontsize=9)
        axis.set_xlabel("number of robots")
        axis.set_xticks(sorted({n for one in series for n in one.values.index}))
        axis.grid(alpha=0.3)
    axes[0, 0].set_ylabel(ylabel)
    figure.suptitle(title, fontsize=11)
    figure.legend(
        list(entries.values()),
        list(entries),
        loc="outside lower center",
        ncols=2,
        fontsize=7,
        frameon=False,
    )
    return figure


def headline_series(
    inputs: Inputs, wanted: tuple[str, ...]
) -> tuple[dict[str, dict[tuple, Series]], dict[str, dict]] | None:
    """The planners of each ``wanted`` suite of the headline rows (:func:`suite_series`) and
    what each suite is; None without rows of any."""
    if inputs.headline_csv is None or not Path(inputs.headline_csv).is_file():
        return None
    rows, suites = load_headline(inputs.headline_csv), load_suites(inputs.headline_suites_csv)
    present = [suite for suite in wanted if suite in set(rows["suite"])]
    if not present:
        return None
    return {s: suite_series(rows, s, _episodes(suites, s)) for s in present}, suites


def _suite_title(suites: dict[str, dict], suite: str) -> str:
    return suites.get(suite, {}).get("title") or suite


def one_shot_block(inputs: Inputs, prefix: str = "") -> Section | None:
    """POGEMA random maps and mazes: CSR by team size."""
    loaded = headline_series(inputs, ONE_SHOT_SUITES)
    if loaded is None:
        return None
    by_suite, suites = loaded
    present = list(by_suite)
    learned = best_of(by_suite, learned_decentralized)
    if not learned:
        return None
    drawn: dict[str, list[Series]] = {}
    for suite in present:
        series = by_suite[suite]
        chosen = [learned[suite], without_learning(series, learned[suite]), series.get(GREEDY_PIBT)]
        chosen += [series.get((name, "")) for name in PUBLISHED_ONE_SHOT]
        drawn[suite] = list({s.key: s for s in chosen if s is not None}.values())
    largest = {
        s: int(max(by_suite[s][learned[s].method, learned[s].execution].values.index))
        for s in present
    }
    titles = {s: _suite_title(suites, s) for s in present}
    stem = "front_pogema_csr"
    figure = series_figure(drawn, titles, "CSR (all agents on target)", "POGEMA one-shot: CSR")
    # the verdict
    best = learned[present[0]]
    where = " and ".join(
        f"{number(*learned[s].at(largest[s]))} on {titles[s]} ({largest[s]} agents)"
        for s in present
    )
    text = f"The best learned planner, **{best.label}**, solves {where}"
    pairs, counterparts = [], []
    for suite in present:
        baseline = without_learning(by_suite[suite], learned[suite])
        if baseline is None:
            continue
        counterparts.append(number(*baseline.at(largest[suite])))
        for n in learned[suite].values.index:
            versus = difference(learned[suite].at(n), baseline.at(n))
            pairs.append((f"{titles[suite]} {n}", versus))
    if pairs:
        text += (
            f"; the same execution without learning {' and '.join(counterparts)} (learned − "
            f"no learning over every team size: {tally(pairs)})"
        )
    others = []
    for name in ("greedy PIBT", *PUBLISHED_ONE_SHOT):
        key = GREEDY_PIBT if name == "greedy PIBT" else (name, "")
        values = [by_suite[s].get(key) for s in present]
        if all(v is not None for v in values):
            shown = " / ".join(number(v.at(largest[s])[0]) for v, s in zip(values, present))
            others.append(f"{name}{' (centralized)' if name == 'LaCAM' else ''} {shown}")
    text += "." + (f" At the same teams: {', '.join(others)}." if others else "")
    table = _largest_table(drawn, largest, titles)
    return Section(
        "## POGEMA one-shot: random maps and mazes\n\n"
        + text
        + " CSR over each suite's episodes; ± one standard error.\n\n"
        + table
        + "\n\n"
        + image_links([stem], "POGEMA one-shot CSR", prefix)
        + "\n",
        figures={stem: figure},
    )


def _largest_table(drawn: dict[str, list[Series]], largest: dict[str, int], titles) -> str:
    """A row per planner, a column per suite at its largest team."""
    labels = list(dict.fromkeys(s.label for series in drawn.values() for s in series))
    cells = {
        (s.label, suite): number(*s.at(largest[suite]))
        for suite, series in drawn.items()
        for s in series
    }
    header = ["planner · execution", *(f"{titles[s]}, {largest[s]}" for s in drawn)]
    return markdown_table(
        header, [[label, *(cells.get((label, s), "") for s in drawn)] for label in labels]
    )


def lifelong_block(inputs: Inputs, prefix: str = "") -> Section | None:
    """POGEMA lifelong: throughput by team size on the random maps, mazes and the warehouse."""
    loaded = headline_series(inputs, LIFELONG_SUITES)
    if loaded is None:
        return None
    by_suite, suites = loaded
    present = list(by_suite)
    best = best_of(by_suite, learned_decentralized, everywhere=False)
    best_guided = best_of(by_suite, guided, everywhere=False)
    # the best decentralized row, learned or not (PIBT's distances under local prices)
    best_local = best_of(
        by_suite, lambda s: not _centralized(s.method) and not guided(s), everywhere=False
    )
    titles = {s: _suite_title(suites, s).removeprefix("POGEMA lifelong (LMAPF), ") for s in present}
    drawn, sentences, largest, pairs = {}, [], {}, []
    for suite in present:
        if suite not in best:
            continue
        series = by_suite[suite]
        learned, prices = best[suite], best_guided.get(suite)
        baseline = without_learning(series, learned)
        chosen = [prices, best_local.get(suite), learned, baseline, series.get(GREEDY_PIBT)]
        chosen.append(series.get(TOKF_RHCR))
        chosen += [series.get((name, "")) for name in PUBLISHED_LIFELONG]
        drawn[suite] = list({s.key: s for s in chosen if s is not None}.values())
        n = largest[suite] = int(max(learned.values.index))
        ours = [s for s in drawn[suite] if s.measured and not _centralized(s.method)]
        top = max(ours, key=lambda s: s.at(n)[0])
        words = [f"{titles[suite]} ({n} robots): **{top.label}**, {number(*top.at(n))}"]
        for name, other in (
            ("Follower", series.get(("Follower", ""))),
            ("tokf's RHCR", series.get(TOKF_RHCR)),
        ):
            if other is not None and not math.isnan(other.at(n)[0]):
                words.append(f"{top.at(n)[0] / other.at(n)[0] - 1:+.0%} against {name}")
        sentences.append(words[0] + " (" + ", ".join(words[1:]) + ")")
        if baseline is not None:
            for m in learned.values.index:
                pairs.append((f"{titles[suite]} {m}", difference(learned.at(m), baseline.at(m))))
    if not drawn:
        return None
    stem = "front_pogema_lifelong"
    figure = series_figure(
        drawn, titles, "throughput (goals a step)", "POGEMA lifelong: throughput"
    )
    text = "The best tokf planner at the largest team: " + "; ".join(sentences) + "."
    if pairs:
        text += (
            " The best decentralized learned planner against the same execution without "
            f"learning: {tally(pairs)}."
        )
    table = _largest_table(drawn, largest, titles)
    return Section(
        "## POGEMA lifelong: throughput\n\n"
        + text
        + " Goals reached a step, ± the standard error where measured. Decentralized: each "
        "robot decides from its window and its communication component's messages (RHCR "
        "plans every robot at once; global traffic prices read every robot's cell and step, "
        "`local` ones only the component's).\n\n"
        + table
        + "\n\n"
        + image_links([stem], "POGEMA lifelong throughput", prefix)
        + "\n",
        figures={stem: figure},
    )


DENSE_COLUMNS = ["robots", "map", "planner", "execution", "method", "cases", "success_rate"]
DENSE_COLUMNS += ["flowtime / lower bound", "vs_no_learning", "vs_no_learning_se"]


def paired_flowtime(learned: Path, plain: Path) -> tuple[float, float]:
    """Learned / no learning − 1 of the flowtime, per case on the cases both solved: the mean
    and its standard error (NaN without two such cases)."""
    a, b = (pd.read_csv(path / "results.csv") for path in (learned, plain))
    both = a.merge(b, on="case_id", suffixes=("_a", "_b"))
    solved = both["success_a"].astype(str).str.lower().isin(["true", "1"])
    solved &= both["success_b"].astype(str).str.lower().isin(["true", "1"])
    ratio = (both["flowtime_a"] / both["flowtime_b"] - 1)[solved]
    if len(ratio) < 2:
        return math.nan, math.nan
    return float(ratio.mean()), float(ratio.std(ddof=1) / math.sqrt(len(ratio)))


def dense_rows(inputs: Inputs) -> pd.DataFrame | None:
    """The dense crowds' test splits (``sweeps/dense.yaml``): a row per setting and planner,
    each learned one with its flowtime against the same execution without learning (paired
    per case), from the evaluations of ``dense_data`` where they exist, else the committed
    ``dense_csv``."""
    rows = crowd_rows(inputs, inputs.dense_data, splits="test_*")
    if rows is not None:
        root = Path(inputs.eval_dir) / inputs.dense_data
        paired = []
        for row in rows.itertuples():
            plain = rows[
                (rows["split"] == row.split)
                & rows["planner"].map(figures.model_of).isin(WITHOUT_LEARNING)
                & (rows["execution"] == row.execution)
            ]
            if figures.model_of(row.planner) in results.LEARNED and not plain.empty:
                folder = root / row.split
                paired.append(
                    paired_flowtime(folder / row.planner, folder / plain["planner"].iloc[0])
                )
            else:
                paired.append((math.nan, math.nan))
        rows = rows.assign(
            vs_no_learning=[p[0] for p in paired], vs_no_learning_se=[p[1] for p in paired]
        )
        return rows[DENSE_COLUMNS]
    if inputs.dense_csv is not None and Path(inputs.dense_csv).is_file():
        return pd.read_csv(inputs.dense_csv, keep_default_na=False, na_values=[""])
    return None


def _rate(row: pd.Series) -> tuple[float, float]:
    rate = float(row["success_rate"])
    return rate, math.sqrt(rate * (1 - rate) / row["cases"])


def dense_block(inputs: Inputs, prefix: str = "") -> Section | None:
    """Dense crowds: success rate and flowtime over its lower bound per setting, the best
    learned planner beside the same execution without learning, greedy PIBT and LaCAM's plan
    (the expert's, centralized)."""
    rows = dense_rows(inputs)
    if rows is None or rows.empty:
        return None
    rows = rows.assign(
        setting=[f"{n} robots, {m}" for n, m in zip(rows["robots"], rows["map"])],
        model=[figures.model_of(p) for p in rows["planner"]],
        execution=rows["execution"].fillna(""),
        success_rate=pd.to_numeric(rows["success_rate"], errors="coerce"),
        bound=pd.to_numeric(rows["flowtime / lower bound"], errors="coerce"),
    )
    stem = "front_dense"
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
    for axis, column, ylabel in (
        (axes[0], "success_rate", "success rate"),
        (axes[1], "bound", "flowtime / lower bound (successful cases)"),
    ):
        table = rows.pivot_table(index="setting", columns="method", values=column, sort=False)
        if not table.empty:
            table.plot.bar(ax=axis, legend=False, rot=0)
        axis.set_ylabel(ylabel)
        axis.grid(alpha=0.3, axis="y")
        axis.set_xlabel("")
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=7, frameon=False)
    figure.suptitle("Dense crowds", fontsize=11)
    sentences = []
    for setting, group in rows.groupby("setting", sort=False):
        learned = group[group["model"].isin(results.LEARNED)]
        if learned.empty:
            continue
        best = learned.sort_values(["success_rate", "bound"], ascending=[False, True]).iloc[0]
        words = (
            f"{setting}: **{best['method']}** solves {number(*_rate(best))} of {best['cases']} "
            f"cases at {number(best['bound'])}× the lower bound"
        )
        versus = (float(best["vs_no_learning"]), float(best["vs_no_learning_se"]))
        if not math.isnan(versus[0]):
            words += f", flowtime {judged(versus)} against no learning (paired per case)"
        others = []
        plain = group[
            group["model"].isin(WITHOUT_LEARNING) & (group["execution"] == best["execution"])
        ]
        for name, found in (
            ("the same execution without learning", plain),
            (
                "greedy PIBT",
                group[(group["model"] == "pibt") & (group["execution"] == GREEDY_PIBT[1])],
            ),
            ("LaCAM's plan (centralized)", group[group["model"] == "expert"]),
        ):
            if not found.empty:
                row = found.iloc[0]
                others.append(f"{name} {number(*_rate(row))} at {number(row['bound'])}×")
        sentences.append(words + (f" ({'; '.join(others)})" if others else ""))
    return Section(
        "## Dense crowds\n\n"
        + ("; ".join(sentences) + ". " if sentences else "")
        + "Success over each split's cases (± the binomial standard error); flowtime over the "
        "sum of shortest-path lengths, successful cases. Every planner's row: "
        f"[suites]({prefix}suites.md).\n\n" + image_links([stem], "dense crowds", prefix) + "\n",
        figures={stem: figure},
    )


NO_LEARNING_LABEL = results.method_label("no_learning")


def lorr_series(ratios: pd.DataFrame) -> pd.DataFrame:
    """The League's planners (columns ``<policy> (<execution>)``) named as every table names
    them; ``pibt`` under an execution is that execution without learning, one series with
    ``no_learning``'s (whose value is kept where both ran)."""
    named: dict[str, pd.Series] = {}
    for planner in sorted(ratios.columns, key=lambda p: not p.startswith("no_learning")):
        policy, _, execution = planner.partition(" (")
        execution = execution.removesuffix(")")
        if policy in WITHOUT_LEARNING:
            policy = "no_learning"
        label = results.method_label(policy, execution)
        named[label] = named[label].fillna(ratios[planner]) if label in named else ratios[planner]
    return pd.DataFrame(named)


def lorr_block(inputs: Inputs, prefix: str = "") -> Section | None:
    """The League of Robot Runners 2023, turning robots: each planner's errands over the
    best-known score, by instance."""
    rows = lorr.merged_rows(inputs.eval_dir, inputs.lorr_csv)
    if rows.empty:
        return None
    rows = rows[(rows["action_model"] == "turning") & rows["best_known_ratio"].notna()]
    if rows.empty:
        return None
    ratios = rows.pivot_table(index="instance", columns="planner", values="best_known_ratio")
    ratios = lorr_series(ratios)
    stem = "front_lorr"
    figure, axis = plt.subplots(figsize=(10, 3.8), layout="constrained")
    ratios.plot.bar(ax=axis, legend=False, rot=0)
    axis.axhline(1.0, color="black", linewidth=0.8)
    axis.set_ylabel("errands / best-known score")
    axis.set_xlabel("instance (MR23-I-..)")
    axis.grid(alpha=0.3, axis="y")
    handles, labels = axis.get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=7, frameon=False)
    figure.suptitle("League of Robot Runners 2023 (turning robots, 1 s a step)", fontsize=11)
    best = ratios.max(axis=1)
    text = (
        f"Under the competition's rules (turning robots, one second a step), the best tokf "
        f"planner reaches {best.min():.3f}-{best.max():.3f} of the best-known scores on the "
        f"{len(best)} instances run ({int((best >= 0.8).sum())} at 0.8 or more; best "
        f"{best.idxmax()}, worst {best.idxmin()})."
    )
    for learned in [c for c in ratios.columns if not c.startswith(NO_LEARNING_LABEL)]:
        execution = learned.partition(" · ")[2]
        plain = f"{NO_LEARNING_LABEL} · {execution}"
        if plain not in ratios:
            continue
        gain = (ratios[learned] - ratios[plain]).dropna()
        text += (
            f" {learned} against the same execution without learning: higher on "
            f"{int((gain > 0).sum())} of {len(gain)} instances, lower on "
            f"{int((gain < 0).sum())} (one run each: no standard error)."
        )
    over = int(rows["steps_over_limit"].fillna(0).sum())
    text += f" Steps over the one-second limit: {over}."
    return Section(
        "## League of Robot Runners 2023\n\n"
        + text
        + f" Every instance's numbers: [suites]({prefix}suites.md).\n\n"
        + image_links([stem], "LoRR 2023", prefix)
        + "\n",
        figures={stem: figure},
    )


PAPER_COLUMNS = ["eval_data", "method", "execution", "num_agents", "success_rate", "cases"]


def paper_rows(inputs: Inputs) -> pd.DataFrame:
    """Fig 5's summary of the paper's methods (a row per method and team size): from the
    evaluations of ``agents_data`` where they exist, else the committed ``paper_csv``."""
    summary = inputs.agents_summary
    if summary is not None:
        rows = summary[summary["method"].isin(results.PAPER_METHODS)]
        if not rows.empty:
            ran = results.executions(inputs.evaluations(inputs.agents_data))
            rows = rows.assign(
                eval_data=inputs.agents_data,
                execution=[ran.get(m, "") for m in rows["method"]],
            )
            return rows[PAPER_COLUMNS]
    if inputs.paper_csv is not None and Path(inputs.paper_csv).is_file():
        return pd.read_csv(inputs.paper_csv)
    return pd.DataFrame(columns=PAPER_COLUMNS)


def paper_block(inputs: Inputs, prefix: str = "") -> Section | None:
    """The paper's reproduction: Fig 5 with its eight models, ORCA and the expert."""
    rows = paper_rows(inputs)
    if rows.empty:
        return None
    data = rows["eval_data"].iloc[0]
    panels = figures.paper_panels(rows["method"])
    stem = "front_paper_fig5"
    figure = figures.curve_panels(
        rows,
        panels,
        {m: results.method_label(m) for m in rows["method"]},
        "success_rate",
        "num_agents",
        "number of robots",
        "success rate",
        f"The paper's Fig 5 ({data}: 20x20 maps, protocol tokf)",
        ylim=(-0.02, 1.02),
        columns=2,
    )
    pooled = {}
    for method, group in rows.groupby("method"):
        cases = group["cases"].sum()
        rate = float((group["success_rate"] * group["cases"]).sum() / cases)
        pooled[method] = (rate, math.sqrt(rate * (1 - rate) / cases))
    lines = []
    for k in (1, 2, 3):
        tokf, sage = pooled.get(f"tokf_sage_k{k}"), pooled.get(f"sage_k{k}")
        if tokf and sage:
            versus = judged(difference(tokf, sage))
            lines.append(f"K = {k}: {number(*tokf)} against {number(*sage)} ({versus})")
    counts = sorted(rows["num_agents"].unique())
    learned = rows[~rows["method"].isin(("expert", "orca"))]
    ran = set(learned["execution"].fillna("")) - {""}
    under = f", each under `{ran.pop()}`" if len(ran) == 1 else ""
    text = (
        f"Over {counts[0]}-{counts[-1]} robots on `{data}` (success rate over every case, ± the "
        f"binomial standard error{under}), TOKF-GraphSAGE against GraphSAGE: "
        + "; ".join(lines)
        + "."
    )
    others = [
        f"{results.method_label(m)} {number(*pooled[m])}"
        for m in ("cnn_only", "gso_k3", "orca", "expert")
        if m in pooled
    ]
    if others:
        text += " " + ", ".join(others) + "."
    return Section(
        "## The paper's reproduction\n\n"
        + text
        + f" The paper's figures and tables in full: [the paper's reproduction]({prefix}paper.md)."
        "\n\n" + image_links([stem], "Fig 5", prefix) + "\n",
        figures={stem: figure},
    )


def replays_block(inputs: Inputs, prefix: str = "") -> Section | None:
    """The replays ``make demo`` leaves beside the report: GIFs (``tokf-animate``) and pages
    for the browser (``tokf-view``)."""
    found = sorted(
        p.name for pattern in ("*.gif", "*.html") for p in Path(inputs.out_dir).glob(pattern)
    )
    if not found:
        return None
    links = " · ".join(f"[{name}]({prefix}{name})" for name in found)
    gifs = [name for name in found if name.endswith(".gif")]
    return Section(
        "## Replays\n\n"
        f"{links} (the `.html` pages play in any browser, offline: `tokf-view`).\n\n"
        + " ".join(f"![{name}]({prefix}{name})" for name in gifs[:1])
        + "\n"
    )


# The front page's blocks in order, each with its line for "Not on this page" when absent.
BLOCKS = (
    (one_shot_block, "POGEMA one-shot: no headline rows ({inputs.headline_csv})"),
    (lifelong_block, "POGEMA lifelong: no headline rows ({inputs.headline_csv})"),
    (
        dense_block,
        "dense crowds: no evaluation of `data={inputs.dense_data}`'s test splits "
        "(`tokf-evaluate --config-dir sweeps --config-name dense`)",
    ),
    (lorr_block, "League of Robot Runners: no run (`tokf-evaluate suite=lorr2023 policy=...`)"),
    (
        paper_block,
        "the paper's reproduction: no evaluation of `{inputs.agents_data}` "
        "(`tokf-evaluate --config-dir sweeps --config-name fig5_6`) and no committed rows",
    ),
    (replays_block, None),
)
