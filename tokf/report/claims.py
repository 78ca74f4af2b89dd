"""The paper's qualitative claims, judged on the numbers the report has: each claim a check
that says whether it holds on one measure (or that the measure cannot judge it)."""

from __future__ import annotations

from collections.abc import Callable

import pandas as pd

from tokf.report.results import METHODS, seed_mean_difference

Check = Callable[[pd.Series], "str | None"]


def verdict(holds: bool) -> str:
    return "**holds**" if holds else "**does not hold**"


def _beats(baseline: str) -> Check:
    def check(scores: pd.Series) -> str | None:
        gnns = [m for m in scores.index if METHODS.get(m) and METHODS[m].hops > 0]
        if baseline not in scores or not gnns:
            return None
        margins = scores[gnns] - scores[baseline]
        return (
            f"{verdict(bool((margins > 0).all()))} (margins {margins.min():+.3f} to "
            f"{margins.max():+.3f})"
        )

    return check


def _tokf_at_least_sage(hops: int) -> Check:
    def check(scores: pd.Series) -> str | None:
        tokf, sage = f"tokf_sage_k{hops}", f"sage_k{hops}"
        if tokf not in scores or sage not in scores:
            return None
        holds = scores[tokf] >= scores[sage]
        return f"{verdict(holds)} ({scores[tokf]:.3f} vs {scores[sage]:.3f})"

    return check


def _rising_with_k(family: str) -> Check:
    def check(scores: pd.Series) -> str | None:
        names = [f"{family}_k{k}" for k in (1, 2, 3) if f"{family}_k{k}" in scores]
        if len(names) < 2:
            return None
        values = [scores[n] for n in names]
        rising = all(b >= a for a, b in zip(values, values[1:]))
        return f"{verdict(rising)} (" + ", ".join(f"{v:.3f}" for v in values) + ")"

    return check


CLAIMS: list[tuple[str, Check]] = [
    ("GNNs beat discrete-ORCA", _beats("orca")),
    ("GNNs beat CNN-only", _beats("cnn_only")),
    *[(f"TOKF >= GraphSAGE at K={k}", _tokf_at_least_sage(k)) for k in (1, 2, 3)],
    ("SR rises with K for GraphSAGE (K=1, 2, 3)", _rising_with_k("sage")),
    ("SR rises with K for TOKF-GraphSAGE (K=1, 2, 3)", _rising_with_k("tokf_sage")),
]


def claim_lines(measures: dict[str, pd.Series]) -> list[str]:
    """One line per claim that some measure (scores by method) can judge."""
    lines = []
    for claim, check in CLAIMS:
        verdicts = [
            f"{measure}: {found}"
            for measure, scores in measures.items()
            if (found := check(scores)) is not None
        ]
        if verdicts:
            lines.append(f"- {claim}: " + "; ".join(verdicts) + ".")
    return lines


# The seeds study's pairs: TOKF vs GraphSAGE at each K, more hops vs fewer, and the paper's
# first claim (every GNN above CNN-only, Figs 5-6) judged at K=3.
SEED_PAIRS = [
    *[(f"tokf_sage_k{k}", f"sage_k{k}", f"TOKF vs GraphSAGE at K={k}") for k in (1, 2, 3)],
    *[
        (f"{model}_k{more}", f"{model}_k{fewer}", f"{name}, K={more} vs K={fewer}")
        for model, name in (("sage", "GraphSAGE"), ("tokf_sage", "TOKF"))
        for more, fewer in ((3, 1), (2, 1), (3, 2))
    ],
    *[
        (f"{model}_k3", "cnn_only", f"{name} (K=3) vs CNN-only")
        for model, name in (("tokf_sage", "TOKF"), ("sage", "GraphSAGE"), ("gso", "GNN-GSO"))
    ],
]


def seed_verdict(first: pd.Series, second: pd.Series) -> str:
    """Success-rate difference of two methods' seed means, judged against its standard error."""
    difference, error = seed_mean_difference(first, second, "success_rate")
    if first["seeds"] < 2 or second["seeds"] < 2:
        judged = "one seed: no spread to judge by"
    elif difference > 2 * error:
        judged = "higher"
    elif difference < -2 * error:
        judged = "lower"
    else:
        judged = "within seed noise"
    return f"{judged} (success rate {difference:+.3f}, standard error {error:.3f})"


def seed_lines(spread: pd.DataFrame) -> list[str]:
    """Each pair of :data:`SEED_PAIRS` that both have seeds under one execution, judged."""
    by_key = spread.set_index(["method", "execution"])
    lines = []
    for execution in sorted(spread["execution"].unique()):
        for first, second, claim in SEED_PAIRS:
            if (first, execution) in by_key.index and (second, execution) in by_key.index:
                judged = seed_verdict(
                    by_key.loc[(first, execution)], by_key.loc[(second, execution)]
                )
                lines.append(f"- {execution}: {claim}: {judged}")
    return lines
