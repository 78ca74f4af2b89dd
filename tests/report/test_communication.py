"""Communication at density: each run against the same execution without learning on the same
cases, families over seeds against CNN-only, verdicts by twice the standard error, and the
report's section from evaluation folders and committed rows."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from tokf.report import communication, results
from tokf.report.report import build_report, every_page
from tokf.report.results import load_evaluations
from tokf.rollout.execution import Execution, preset

DENSE = "pibt_give_way_make_way_unstuck3"
SPLIT = "test_032_0150"
BOUND = 100.0  # every case's lower bound


def label(name: str) -> str:
    return Execution.from_dict(preset(name)).label()


def write_eval(
    root: Path,
    folder: str,
    flowtimes: list[float | None],
    execution: str = DENSE,
    split: str = SPLIT,
    num_agents: int | list[int] = 150,
):
    """An evaluation of ``len(flowtimes)`` cases of ``num_agents`` robots (one number for all,
    or one per case, as a suite's run of several team sizes; None: a failed case)."""
    path = root / split / folder
    path.mkdir(parents=True)
    pd.DataFrame(
        {
            "case_id": [f"case-{i}" for i in range(len(flowtimes))],
            "num_agents": num_agents,
            "success": [f is not None for f in flowtimes],
            "flowtime": [f if f is not None else 999.0 for f in flowtimes],
            "flowtime_opt": BOUND,
            "flowtime_lower_bound": BOUND,
            "agents_on_goal": 150,
            "height": 32,
            "width": 32,
            "success_latched": [f is not None for f in flowtimes],
            "flowtime_latched": [f if f is not None else 999.0 for f in flowtimes],
            "protocol": "tokf",
            "execution": label(execution),
        }
    ).to_csv(path / "results.csv", index=False)
    summary = {
        "policy": folder.rsplit("-", 1)[0],  # <policy>-<execution>
        "instances": f"outputs/data/dense/{split}",
        "execution": Execution.from_dict(preset(execution)).to_dict(),
        "cases": len(flowtimes),
        "success_rate": sum(f is not None for f in flowtimes) / len(flowtimes),
    }
    (path / "summary.json").write_text(json.dumps(summary))


def run_folder(graph: str, seed: int, execution: str = DENSE) -> str:
    hops = 1 if graph == "none" else 3
    return f"comm_dense-{graph}-k{hops}-seed{seed}-{execution}"


def test_a_run_is_measured_against_no_learning_on_the_cases_both_solved(tmp_path):
    write_eval(tmp_path / "comm_dense", run_folder("tokf_sage", 0), [120.0, 150.0, None])
    write_eval(tmp_path / "comm_dense", run_folder("none", 0), [130.0, 130.0, 130.0])
    write_eval(tmp_path / "dense", f"no_learning-{DENSE}", [150.0, 150.0, None])
    write_eval(tmp_path / "dense", "no_learning-default", [100.0, 100.0, 100.0], "paper")
    runs = communication.per_run(
        load_evaluations(tmp_path, "comm_dense"), load_evaluations(tmp_path, "dense")
    )
    rows = runs.set_index("family")
    tokf = rows.loc["TOKF-GraphSAGE"]
    assert tokf["success_rate"] == pytest.approx(2 / 3)
    assert tokf["flowtime_over_lower_bound"] == pytest.approx((1.2 + 1.5) / 2)
    # Cases 0 and 1 both solved: 120/150 - 1 and 150/150 - 1; the paper-run row is not its kind.
    assert tokf["flowtime_vs_no_learning"] == pytest.approx((-0.2 + 0.0) / 2)
    cnn = rows.loc["CNN-only"]
    assert (cnn["hops"], cnn["seed"], cnn["cases"]) == (1, 0, 3)
    assert cnn["flowtime_vs_no_learning"] == pytest.approx((130 / 150 - 1) * 2 / 2)
    assert set(runs["robots"]) == {150} and set(runs["execution"]) == {label(DENSE)}


def test_a_run_without_its_no_learning_counterpart_has_no_change(tmp_path):
    write_eval(tmp_path / "comm_dense", run_folder("sage", 1), [110.0, 120.0])
    write_eval(tmp_path / "dense", "no_learning-default", [100.0, 100.0], "paper")
    runs = communication.per_run(
        load_evaluations(tmp_path, "comm_dense"), load_evaluations(tmp_path, "dense")
    )
    assert math.isnan(runs["flowtime_vs_no_learning"].iloc[0])
    assert runs["flowtime_over_lower_bound"].iloc[0] == pytest.approx(1.15)


def summary_of(values: dict[str, list[float]]) -> pd.DataFrame:
    rows = [
        {
            "split": SPLIT,
            "robots": 150,
            "family": family,
            "hops": 3,
            "seed": seed,
            "execution": "dense",
            "cases": 10,
            "success_rate": 1.0,
            "flowtime_over_lower_bound": value,
            "flowtime_vs_no_learning": value - 1.5,
        }
        for family, series in values.items()
        for seed, value in enumerate(series)
    ]
    return communication.over_seeds(pd.DataFrame(rows, columns=communication.PER_RUN_COLUMNS))


def test_families_are_judged_against_cnn_only_by_twice_the_standard_error_over_seeds():
    summary = summary_of(
        {
            "TOKF-GraphSAGE": [1.30, 1.31, 1.32],  # 0.10 below CNN-only, errors ~0.006
            "GraphSAGE": [1.38, 1.42, 1.41],  # within noise of it
            "CNN-only": [1.40, 1.41, 1.42],
        }
    )
    row = summary.set_index("family")
    value, error = results.seed_mean_difference(
        row.loc["TOKF-GraphSAGE"], row.loc["CNN-only"], "flowtime_over_lower_bound"
    )
    assert value == pytest.approx(-0.10)
    assert error == pytest.approx(math.sqrt(0.01**2 / 3 + 0.01**2 / 3))
    lines = "\n".join(communication.verdict_lines(summary))
    assert "TOKF-GraphSAGE vs CNN-only: shorter paths (flowtime / lower bound -0.100" in lines
    assert "GraphSAGE vs CNN-only: within seed noise" in lines
    # Against no learning (1.5): every family is shorter, beyond its error.
    assert lines.count("vs no learning: shorter paths") == 3
    assert "success" not in lines.split("vs CNN-only")[1].split("\n")[0]  # equal success: unsaid


@pytest.mark.parametrize("suffix", sorted(communication.VARIANTS))
def test_a_family_s_variant_is_judged_against_the_family_without_it(tmp_path, suffix):
    # Its runs are named <graph><suffix> (_intent, _fov15), as sweeps/comm_mazes.yaml's header
    # trains them.
    words = communication.VARIANTS[suffix][0]
    for seed in range(2):
        write_eval(tmp_path / "comm_dense", run_folder("tokf_sage" + suffix, seed), [110.0, 120.0])
        write_eval(tmp_path / "comm_dense", run_folder("tokf_sage", seed), [130.0, 140.0])
        write_eval(tmp_path / "comm_dense", run_folder("none", seed), [110.0, 121.0])
    runs = communication.per_run(load_evaluations(tmp_path, "comm_dense"), pd.DataFrame())
    variant = "TOKF-GraphSAGE" + words
    assert set(runs["family"]) == {variant, "TOKF-GraphSAGE", "CNN-only"}
    lines = communication.verdict_lines(communication.over_seeds(runs))
    # 1.15 against its own family's 1.35 (no spread: any difference is beyond the error) ...
    assert any(f"{variant} vs TOKF-GraphSAGE: shorter paths" in x for x in lines)
    # ... and never against CNN-only, whose 1.155 it would merely equal.
    assert not any(f"{words} vs CNN-only" in line for line in lines)
    assert any("- 150 robots (`test_032_0150`): TOKF-GraphSAGE vs CNN-only" in x for x in lines)
    table = communication.table(communication.over_seeds(runs))
    assert list(table.index) == ["TOKF-GraphSAGE", variant, "CNN-only"]
    from tokf.report.communication import DENSE_STUDY
    from tokf.report.pages.communication import communication_section_of

    section = communication_section_of(DENSE_STUDY, runs, ["here"], None)
    assert f"A family `{words.strip()}` adds" in section.text
    assert "is judged against the same family without it" in section.text
    plain = communication_section_of(DENSE_STUDY, runs[runs["hops"] == 1], ["here"], None)
    assert words not in plain.text


def test_one_seed_is_not_judged():
    lines = communication.verdict_lines(summary_of({"GNN-GSO": [1.3], "CNN-only": [1.4, 1.5]}))
    where = f"- 150 robots (`{SPLIT}`)"
    assert lines == [
        f"{where}: GNN-GSO vs CNN-only: one seed, no spread",
        f"{where}: CNN-only vs no learning: within seed noise (-5.0 ± 5.0 % flowtime)",
    ]


def test_committed_rows_fill_in_the_runs_not_measured_here():
    measured = pd.DataFrame(
        [[SPLIT, 150, "CNN-only", 1, 0, "dense", 10, 1.0, 1.40, -0.05, 0.0]],
        columns=communication.PER_RUN_COLUMNS,
    )
    committed = pd.DataFrame(  # committed before the success change was a column
        [
            [SPLIT, 150, "CNN-only", 1, 0, "dense", 10, 1.0, 9.99, 9.99],  # measured again here
            [SPLIT, 150, "CNN-only", 1, 1, "dense", 10, 1.0, 1.42, -0.04],
        ],
        columns=communication.PER_RUN_COLUMNS[:-1],
    )
    runs = communication.joined(measured, committed)
    assert sorted(runs["flowtime_over_lower_bound"]) == [1.40, 1.42]
    assert list(runs.columns) == communication.PER_RUN_COLUMNS
    assert runs["success_vs_no_learning"].isna().tolist() == [False, True]


def test_the_report_has_the_section_and_keeps_the_runs_out_of_the_learning_table(tmp_path):
    eval_dir = tmp_path / "eval"
    for seed, (tokf, cnn) in enumerate([(120.0, 140.0), (121.0, 139.0)]):
        write_eval(eval_dir / "comm_dense", run_folder("tokf_sage", seed), [tokf, tokf])
        write_eval(eval_dir / "comm_dense", run_folder("none", seed), [cnn, cnn + 2])
    write_eval(eval_dir / "dense", f"no_learning-{DENSE}", [150.0, 150.0])
    write_eval(eval_dir / "dense", f"tokf_sage_k3_ctg_dense_all-{DENSE}", [130.0, 130.0])
    out_dir = tmp_path / "report"
    readme = build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out_dir)
    text = every_page(readme.parent)
    assert "## Communication at density" in text
    assert "TOKF-GraphSAGE vs CNN-only: shorter paths" in text
    per_run = pd.read_csv(out_dir / "comm_dense_per_run.csv")
    assert len(per_run) == 4 and set(per_run["seed"]) == {0, 1}
    learned = pd.read_csv(out_dir / "learning_vs_no_learning.csv")["learned_dir"]
    assert len(learned) == 1 and "tokf_sage_k3_ctg_dense_all" in learned.iloc[0]


def test_several_executions_are_named_where_each_is_judged():
    one = summary_of({"GNN-GSO": [1.30, 1.31], "CNN-only": [1.40, 1.41]})
    other = one.assign(execution="until goal")
    both = pd.concat([one, other], ignore_index=True)
    lines = communication.verdict_lines(both)
    assert {line.split(":")[0] for line in lines} == {
        f"- 150 robots (`{SPLIT}`), dense",
        f"- 150 robots (`{SPLIT}`), until goal",
    }
    assert set(communication.table(both).columns) == {"150 robots, dense", "150 robots, until goal"}
    assert list(communication.table(one).columns) == ["150 robots"]


REPAIR = "pibt_give_way_make_way_until_goal_repair"
MAZES = "pogema_mazes_1-4"


def test_a_suite_run_of_several_team_sizes_is_a_row_per_team_size_beside_its_no_learning_row(
    tmp_path,
):
    eval_dir = tmp_path / "eval"
    root = eval_dir / "comm_mazes"
    teams = [48, 48, 64, 64]
    for seed, flowtimes in enumerate([[90.0, 100.0, 150.0, None], [95.0, 100.0, 160.0, 180.0]]):
        folder = f"comm_mazes-tokf_sage-k3-seed{seed}-{REPAIR}"
        write_eval(root, folder, flowtimes, REPAIR, MAZES, teams)
        folder = f"comm_mazes-none-k1-seed{seed}-{REPAIR}"
        write_eval(root, folder, [100.0, 100.0, 200.0, 200.0], REPAIR, MAZES, teams)
    write_eval(root, f"no_learning-{REPAIR}", [100.0, 100.0, 200.0, None], REPAIR, MAZES, teams)
    evaluations = load_evaluations(eval_dir, "comm_mazes")
    runs = communication.per_run(evaluations, evaluations).set_index(["family", "seed", "robots"])
    assert len(runs) == 8  # 2 families x 2 seeds x 2 team sizes; no_learning is not a run
    first = runs.loc[("TOKF-GraphSAGE", 0, 64)]
    assert first["cases"] == 2 and first["success_rate"] == 0.5
    assert first["flowtime_vs_no_learning"] == pytest.approx(150 / 200 - 1)
    # Paired per case over the cases both ran: both fail the second 64-robot case.
    assert first["success_vs_no_learning"] == 0.0
    assert runs.loc[("TOKF-GraphSAGE", 1, 64), "success_vs_no_learning"] == 0.5
    assert runs.loc[("TOKF-GraphSAGE", 1, 48), "flowtime_vs_no_learning"] == pytest.approx(
        (95 / 100 - 1) / 2
    )
    out_dir = tmp_path / "report"
    text = every_page(build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out_dir).parent)
    section = text.split("## Communication in crowded mazes")[1].split("\n## ")[0]
    assert "| 48 robots | 64 robots |" in section.replace("  ", " ")
    assert f"- 64 robots (`{MAZES}`): TOKF-GraphSAGE vs CNN-only: shorter paths" in section
    assert len(pd.read_csv(out_dir / "comm_mazes_per_run.csv")) == 8
    # Its runs are the study's, not rows of the learning table.
    learning = out_dir / "learning_vs_no_learning.csv"
    assert not learning.exists() or "comm_mazes-" not in learning.read_text()


def test_success_against_no_learning_is_judged_where_it_differs():
    summary = summary_of({"TOKF-GraphSAGE": [1.30, 1.31, 1.32], "CNN-only": [1.40, 1.41, 1.42]})
    lines = communication.verdict_lines(summary)
    assert not any("success" in line for line in lines)  # not measured: unsaid
    family = summary["family"] == "TOKF-GraphSAGE"
    summary["success_vs_no_learning_mean"] = [-0.030 if f else 0.0 for f in family]
    summary["success_vs_no_learning_std"] = 0.005
    lines = communication.verdict_lines(summary)
    (tokf,) = [line for line in lines if "TOKF-GraphSAGE vs no learning" in line]
    assert tokf.endswith("; success lower (-0.030 ± 0.003)")
    (cnn,) = [line for line in lines if "CNN-only vs no learning" in line]
    assert "success" not in cnn  # equal: unsaid
