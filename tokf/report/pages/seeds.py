"""The seeds page (``seeds.md``): the paper's comparisons over training seeds."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from tokf.report import results
from tokf.report.claims import seed_lines
from tokf.report.pages import Inputs, Page, Section
from tokf.report.tables import frame_markdown, rows_not_in, table_files

log = logging.getLogger(__name__)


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


PAGE = Page(
    "seeds.md",
    "Training seeds",
    "the paper's comparisons repeated over training seeds: means and spreads",
    ((seeds_section, "seeds: no evaluation under {inputs.eval_dir}/seeds (sweeps/seeds)"),),
)
