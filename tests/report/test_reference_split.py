"""The report's summaries split the flowtime increase by whether the reference is optimal, and
read results older than the ``reference_optimal`` column."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest

from tokf.report.results import summarize_cases

HEADER = "method,num_agents,success,flowtime,flowtime_opt,agents_on_goal,reference_solver,"
ROWS = (
    HEADER
    + """reference_optimal,reference_bound
a,40,True,110,100,40,cbs,True,1.0
a,40,True,120,100,40,ecbs,False,1.05
a,40,False,300,100,39,lacam,False,1.2
a,40,True,50,,40,,,
"""
)


def read(text: str) -> pd.DataFrame:
    cases = pd.read_csv(io.StringIO(text))
    cases["success"] = cases["success"].astype(str).str.lower().isin(["true", "1"])
    return cases


def test_the_increase_splits_by_the_references_optimality():
    (row,) = summarize_cases(read(ROWS), ["method", "num_agents"]).to_dict("records")
    assert row["flowtime_increase"] == pytest.approx(0.15)
    assert row["flowtime_increase_optimal"] == pytest.approx(0.10)
    assert row["flowtime_increase_bounded"] == pytest.approx(0.20)  # the failure is left out
    assert row["reference_optimal_share"] == pytest.approx(1 / 3)  # of the cases with one
    assert row["cases"] == 4


def test_older_results_say_it_through_the_solver_or_not_at_all():
    without = read(ROWS).drop(columns=["reference_optimal", "reference_bound"])
    (row,) = summarize_cases(without, ["method"]).to_dict("records")
    assert row["flowtime_increase_optimal"] == pytest.approx(0.10)  # CBS's plans are optima
    assert row["reference_optimal_share"] == pytest.approx(1 / 3)
    older = without.drop(columns=["reference_solver"])
    (row,) = summarize_cases(older, ["method"]).to_dict("records")
    assert row["flowtime_increase"] == pytest.approx(0.15)
    assert np.isnan(row["flowtime_increase_optimal"]) and np.isnan(row["reference_optimal_share"])
