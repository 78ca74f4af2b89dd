"""Evaluations in W&B (offline): what tokf-evaluate logs is its results.csv, and tokf-report
reads the runs back."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from support import run

from tokf.tracking import TrackingConfig, restore_runs


@pytest.fixture(scope="module")
def logged(smoke_dataset, tmp_path_factory):
    """One evaluation of the smoke test split, logged to an offline W&B folder."""
    root = tmp_path_factory.mktemp("tracked")
    out = root / "eval" / "smoke" / "test" / "pibt"
    result = run(
        "tokf-evaluate",
        "policy=pibt",
        f"instances={smoke_dataset}/test",
        f"out_dir={out}",
        "tracking=wandb",
        f"tracking.dir={root / 'wandb'}",
        "progress=false",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return root, out


def test_the_logged_tables_are_the_evaluations_files(logged, tmp_path):
    root, out = logged
    (restored,) = restore_runs(root / "wandb", tmp_path)
    assert restored == tmp_path / "smoke" / "test" / "pibt"  # the sweeps' layout
    written = pd.read_csv(out / "results.csv")
    pd.testing.assert_frame_equal(pd.read_csv(restored / "results.csv"), written)
    assert json.loads((restored / "summary.json").read_text()) == json.loads(
        (out / "summary.json").read_text()
    )
    # the per-team-size table: a row per number of agents, its success rate the summary's
    (run_dir,) = (root / "wandb" / "wandb").glob("offline-run-*")
    (per_n,) = (run_dir / "files" / "media" / "table").glob("by_num_agents_*.table.json")
    table = json.loads(per_n.read_text())
    rows = [dict(zip(table["columns"], row)) for row in table["data"]]
    summary = json.loads((out / "summary.json").read_text())
    assert [r["num_agents"] for r in rows] == sorted(written["num_agents"].unique())
    assert rows[0]["success_rate"] == pytest.approx(summary["success_rate"])
    assert (out / "view.html").is_file()  # the viewer page, logged as an artifact


def test_the_report_reads_the_runs_back(logged, tmp_path):
    root, _ = logged
    result = run(
        "tokf-report",
        f"eval_dir={tmp_path / 'no-evaluations'}",
        f"wandb_dir={root / 'wandb'}",
        "agents_data=smoke",
        f"runs_dir={tmp_path / 'runs'}",
        f"out_dir={tmp_path / 'report'}",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    table = pd.read_csv(tmp_path / "report" / "table_comparison.csv", index_col=0)
    assert "PIBT (greedy, nothing learned) · argmax, pibt" in table.index


def test_unknown_tracking_settings_are_an_error():
    with pytest.raises(ValueError, match="unknown settings"):
        TrackingConfig.from_dict({"projekt": "tokf"})
