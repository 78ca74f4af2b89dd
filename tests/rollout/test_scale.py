"""Beyond CBS: a dataset planned by LaCAM, evaluated against its lower bound, in the report."""

from __future__ import annotations

import json
import shutil

import pandas as pd
from support import run

from tokf.report.report import build_report, every_page


def test_lacam_dataset_evaluates_against_the_lower_bound(tmp_path):
    data = tmp_path / "data"
    result = run("tokf-generate", "data=smoke", "data.solver.name=lacam", f"out_dir={data}",
                 "num_workers=1", "progress=false")
    assert result.returncode == 0, result.stderr[-2000:]
    out = tmp_path / "eval" / "scale" / "test" / "pibt"
    result = run("tokf-evaluate", "policy=pibt", f"instances={data}/test", f"out_dir={out}",
                 "batch_size=1", "progress=false")
    assert result.returncode == 0, result.stderr[-2000:]
    rows = pd.read_csv(out / "results.csv")
    assert (rows["reference_solver"] == "lacam").all()
    # LaCAM's plan (the horizon's reference) is never shorter than the lower bound
    assert (rows["flowtime_opt"] >= rows["flowtime_lower_bound"]).all()
    summary = json.loads((out / "summary.json").read_text())
    solved = rows[rows["success"]]
    expected = (solved["flowtime"] / solved["flowtime_lower_bound"]).mean()
    assert abs(summary["flowtime_over_lower_bound"] - expected) < 1e-9
    assert summary["flowtime_over_lower_bound"] >= 1.0
    assert summary["seconds_per_step"] > 0 and summary["peak_rss_mb"] > 0
    readme = build_report(tmp_path / "eval", tmp_path / "runs", tmp_path / "zoo",
                          tmp_path / "report", scale_data="scale")
    text = every_page(readme.parent)
    assert "## Many robots" in text and "pibt" in text.split("## Many robots")[1]

    # the dense-crowds table reads data=dense's test splits only (the valid_* splits choose)
    shutil.copytree(out, tmp_path / "eval" / "dense" / "test_032_0150" / "pibt")
    shutil.copytree(out, tmp_path / "eval" / "dense" / "valid_032_0150" / "chosen-on-valid")
    readme = build_report(tmp_path / "eval", tmp_path / "runs", tmp_path / "zoo",
                          tmp_path / "report", scale_data="scale", dense_data="dense")
    dense = (readme.parent / "suites.md").read_text().split("## Dense crowds")[1].split("\n## ")[0]
    assert "pibt" in dense and "chosen-on-valid" not in dense
    assert "## Dense crowds" in readme.read_text()  # and a block of the front page
    assert (tmp_path / "report" / "dense.csv").exists()
