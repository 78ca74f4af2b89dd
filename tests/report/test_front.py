"""The front page: the planners each block picks, and verdicts that say a difference only beyond
two standard errors."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from tokf.report.headline import COLUMNS
from tokf.report.pages import Inputs
from tokf.report.pages.front import (
    best_of,
    difference,
    judged,
    lifelong_block,
    lorr_series,
    one_shot_block,
    suite_series,
    tally,
    without_learning,
)

REPAIR = "argmax, pibt, repair 32"


def headline_rows(rows: list[tuple]) -> pd.DataFrame:
    """``(suite, method, execution, num_agents, metric, value, source)`` rows as text."""
    frame = pd.DataFrame([(*row, "") for row in rows], columns=list(COLUMNS), dtype=str)
    return frame.fillna("")


def one_shot(learned: dict[int, float], plain: dict[int, float]) -> pd.DataFrame:
    rows = []
    for suite in ("pogema_random", "pogema_mazes"):
        for n, v in learned.items():
            rows.append(
                (suite, "tokf_sage_k3_ctg_mixed", REPAIR, str(n), "CSR", str(v), "measured")
            )
            rows.append(
                (suite, "cnn_only_ctg_long", "sample, pibt", str(n), "CSR", "0.1", "measured")
            )
            rows.append((suite, "no_learning", REPAIR, str(n), "CSR", str(plain[n]), "measured"))
            rows.append((suite, "pibt", "argmax, pibt", str(n), "CSR", "0.2", "measured"))
            rows.append((suite, "LaCAM", "", str(n), "CSR", "1.0", "published: theirs"))
            rows.append((suite, "SCRIMP", "", str(n), "CSR", "0.9", "published: theirs"))
    return headline_rows(rows)


def test_a_success_rate_gets_its_binomial_standard_error():
    rows = one_shot({8: 0.5, 16: 1.0}, {8: 0.5, 16: 1.0})
    series = suite_series(rows, "pogema_random", episodes=128)
    learned = series[("tokf_sage_k3_ctg_mixed", REPAIR)]
    assert learned.at(8) == (0.5, pytest.approx(math.sqrt(0.25 / 128)))
    assert learned.at(16) == (1.0, 0.0)
    assert math.isnan(learned.at(32)[0])  # a team size it did not run


def test_the_best_learned_planner_and_its_counterpart_without_learning():
    rows = one_shot({8: 0.9, 16: 0.8}, {8: 0.9, 16: 0.7})
    by_suite = {s: suite_series(rows, s, 128) for s in ("pogema_random", "pogema_mazes")}
    best = best_of(by_suite, lambda s: s.method not in ("no_learning", "pibt", "LaCAM", "SCRIMP"))
    assert {s.method for s in best.values()} == {"tokf_sage_k3_ctg_mixed"}
    assert (
        without_learning(by_suite["pogema_random"], best["pogema_random"]).method == "no_learning"
    )
    # a distance bias on PIBT's own ranking changes nothing: the counterpart drops it
    biased = headline_rows(
        [("s", "m", "argmax, pibt, distance x2, repair 32", "8", "throughput", "1", "measured"),
         ("s", "pibt", REPAIR, "8", "throughput", "0.9", "measured")]
    )  # fmt: skip
    series = suite_series(biased, "s", math.nan)
    assert without_learning(series, series[("m", "argmax, pibt, distance x2, repair 32")]).key == (
        f"pibt ({REPAIR})"
    )


def test_differences_count_only_beyond_two_standard_errors():
    assert judged(difference((0.9, 0.01), (0.8, 0.01))).endswith("beyond 2 SE")
    assert judged(difference((0.81, 0.02), (0.8, 0.02))).endswith("within noise")
    pairs = [("a", (0.1, 0.01)), ("b", (-0.1, 0.01)), ("c", (0.0, 0.01)), ("d", (0.01, 0.01))]
    assert tally(pairs).startswith(
        "above beyond 2 SE at a; below beyond 2 SE at b; within noise at 2 of 4 (unpaired"
    )
    assert "no standard errors" in tally([("a", (0.1, math.nan))])


def test_the_one_shot_verdict_names_the_planners_and_judges_learning(tmp_path):
    rows = one_shot({8: 1.0, 16: 0.95}, {8: 1.0, 16: 0.5})
    headline = tmp_path / "headline.csv"
    rows.to_csv(headline, index=False)
    suites = tmp_path / "suites.csv"
    suites.write_text(
        "suite,title,setting,episodes\npogema_random,random,,128\npogema_mazes,mazes,,128\n"
    )
    inputs = Inputs(tmp_path, tmp_path, tmp_path, tmp_path, headline_csv=headline,
                    headline_suites_csv=suites)  # fmt: skip
    block = one_shot_block(inputs)
    assert (
        "**TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on crowds · argmax, pibt, repair 32**"
        in (block.text)
    )
    # 0.95 against 0.50 at 16 agents on both suites: beyond; 1.0 against 1.0 at 8: within
    assert "above beyond 2 SE at random 16, mazes 16" in block.text
    assert "within noise at 2 of 4" in block.text
    assert "LaCAM (centralized) 1.000 / 1.000" in block.text
    assert len(block.figures["front_pogema_csr"].axes) == 2  # a panel per suite
    assert lifelong_block(inputs) is None  # no lifelong rows: no block


def test_lorr_pibt_and_no_learning_under_one_execution_are_one_series():
    ratios = pd.DataFrame(
        {"pibt (argmax, pibt)": [0.5, 0.4], "no_learning (argmax, pibt)": [0.5, None],
         "tokf_sage_k3_ctg_mixed (argmax, pibt)": [0.6, 0.3]},
        index=["I-01", "I-02"],
    )  # fmt: skip
    named = lorr_series(ratios)
    assert list(named.columns) == [
        "no learning (PIBT's distances) · argmax, pibt",
        "TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on crowds · argmax, pibt",
    ]
    assert named.iloc[:, 0].tolist() == [0.5, 0.4]  # no_learning's kept, pibt's fills the gap
