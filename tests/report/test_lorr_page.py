"""The League of Robot Runners page: runs joined with committed rows, one table per action model,
shortened runs left out."""

from __future__ import annotations

import pandas as pd

from tokf.report import lorr


def write_run(eval_dir, name, rows):
    folder = eval_dir / "lorr2023" / name
    folder.mkdir(parents=True)
    pd.DataFrame(rows).to_csv(folder / "results.csv", index=False)


def row(instance="I-03", errands=1000, steps=500, ratio=0.3287, model="turning", policy="pibt"):
    return {"instance": instance, "map": "random-32-32-20", "num_agents": 200, "steps": steps,
            "action_model": model, "errands": errands, "best_known": 3042,
            "best_known_ratio": ratio, "step_time_median_s": 0.01, "step_time_p99_s": 0.02,
            "steps_over_limit": 0, "invalid_steps": 0, "peak_rss_mb": 300.0, "policy": policy,
            "execution": "argmax, pibt"}


def test_runs_replace_committed_rows_and_shortened_runs_are_left_out(tmp_path):
    write_run(tmp_path, "pibt", [row(errands=1200, ratio=0.39), row("I-04", steps=50, ratio=None)])
    write_run(tmp_path, "four", [row(model="four_connected", errands=2000, ratio=0.66)])
    committed = tmp_path / "lorr2023.csv"
    old = pd.DataFrame([row(errands=900), row(errands=1500, policy="no_learning")])
    old["planner"] = old.apply(lorr.planner_name, axis=1)
    old.to_csv(committed, index=False)
    rows = lorr.merged_rows(tmp_path, committed)
    turning = rows[rows["action_model"] == "turning"].set_index("planner")["errands"]
    assert turning.to_dict() == {"no_learning (argmax, pibt)": 1500, "pibt (argmax, pibt)": 1200}
    assert "I-04" not in set(rows["instance"])  # 50 of 500 steps: no score
    text = lorr.lorr_markdown(rows)
    assert "| I-03 | random-32-32-20 | 200 | 500 | 1,500 | 1,200 | 3,042 | 0.493 | 0.020 |" in text
    assert "four-connected robots: not comparable" in text
    lorr.write_rows(rows, committed)
    assert len(pd.read_csv(committed)) == 3


def test_no_rows_no_page(tmp_path):
    assert lorr.lorr_markdown(lorr.merged_rows(tmp_path, None)) is None
