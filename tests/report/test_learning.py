"""Learning vs no learning: counterparts paired by what ran, paired differences and standard
errors against hand computation, missing counterparts named with their commands."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from tokf.report import learning
from tokf.report.report import build_report, every_page
from tokf.rollout.execution import Execution, preset

SPLIT = "outputs/data/demo/agents_010"
BEST = "pibt_give_way_make_way_until_goal"


def settings(name: str | None) -> dict | None:
    return None if name is None else Execution.from_dict(preset(name)).to_dict()


def write_eval(
    root: Path,
    folder: str,
    policy: str,
    execution: str | None,
    successes: list[int],
    costs: list[float] | None = None,
    instances: str = SPLIT,
    num_agents: int = 10,
    first_case: int = 0,
) -> Path:
    """An evaluation as tokf-evaluate writes it, with the columns the comparison reads."""
    path = root / folder
    path.mkdir(parents=True)
    costs = costs or [100.0] * len(successes)
    label = "" if execution is None else Execution.from_dict(settings(execution)).label()
    pd.DataFrame(
        {
            "case_id": [f"case-{first_case + i}" for i in range(len(successes))],
            "num_agents": num_agents,
            "success": [bool(s) for s in successes],
            "flowtime": costs,
            "success_latched": [bool(s) for s in successes],
            "flowtime_latched": costs,
            "protocol": "tokf",
            "execution": label,
        }
    ).to_csv(path / "results.csv", index=False)
    summary = {"policy": policy, "instances": instances, "execution": settings(execution)}
    (path / "summary.json").write_text(json.dumps(summary))
    return path


def write_suite(root: Path, folder: str, policy: str, execution: str, csr: dict[int, list[int]],
                soc: dict[int, list[int]], seed: int = 1, simulator: str = "tokf") -> None:
    """A POGEMA suite run: an episode a row (``<map>-n<N>-s<seed>``), CSR and SoC."""
    path = root / folder
    path.mkdir(parents=True)
    rows = [
        {
            "case_id": f"map{i}-n{n}-s{seed}",
            "num_agents": n,
            "success": bool(s),
            "flowtime": 0,
            "seed": seed,
            "CSR": float(s),
            "SoC": soc[n][i],
        }
        for n, values in csr.items()
        for i, s in enumerate(values)
    ]
    pd.DataFrame(rows).to_csv(path / "results.csv", index=False)
    summary = {"policy": policy, "suite": "pogema_mazes", "simulator": simulator,
               "execution": settings(execution), "protocol": "pogema"}
    (path / "summary.json").write_text(json.dumps(summary))


def write_lifelong(path: Path, columns: dict, throughput: list[float], summary: dict) -> None:
    """A lifelong evaluation: results.csv with ``columns`` and each case's throughput."""
    path.mkdir(parents=True)
    pd.DataFrame({**columns, "throughput": throughput}).to_csv(path / "results.csv", index=False)
    (path / "summary.json").write_text(json.dumps(summary))


def by_planner(table: pd.DataFrame, planner_start: str) -> pd.DataFrame:
    return table[table["planner"].str.startswith(planner_start)]


def test_paired_difference_and_standard_error_match_hand_computation():
    first = pd.Series([1, 1, 1, 0, 1], index=list("abcde"))
    second = pd.Series([1, 0, 1, 0, 0], index=list("abcde"))
    found = learning.paired(first, second)
    # differences 0, 1, 0, 0, 1: mean 0.4, sd sqrt(((3 x 0.16) + (2 x 0.36)) / 4) = sqrt(0.3)
    assert found.cases == 5 and found.first == 0.8 and found.second == pytest.approx(0.4)
    assert found.difference == pytest.approx(0.4)
    assert found.error == pytest.approx(math.sqrt(0.3) / math.sqrt(5))
    assert learning.judged(found) == "within noise"  # 0.4 < 2 x 0.245
    # eight cases, the learned one solves four more: +0.5, sd sqrt(8 x 0.25 / 7)
    clear = learning.paired(pd.Series([1] * 8), pd.Series([1, 1, 1, 1, 0, 0, 0, 0]))
    assert clear.error == pytest.approx(math.sqrt(2 / 7) / math.sqrt(8))
    assert learning.judged(clear) == "higher, beyond 2 SE"
    # every case the same way: no spread, and a difference that counts
    worse = learning.paired(pd.Series([0] * 8), pd.Series([1] * 8))
    assert worse.error == 0 and learning.judged(worse) == "lower, beyond 2 SE"
    # only the cases both ran are paired
    partial = learning.paired(first, second.drop(["d", "e"]))
    assert partial.cases == 3 and partial.difference == pytest.approx(1 / 3)
    assert learning.judged(learning.paired(first[:1], second[:1])).startswith("one case")


def test_counterparts_are_paired_by_cases_robots_and_execution_not_folder(tmp_path):
    root = tmp_path / "eval"
    write_eval(root, "demo/agents_010/tokf_sage_k3_ctg_mixed", "tokf_sage_k3_ctg_mixed", BEST,
               [1, 1, 1, 0, 1], costs=[90, 80, 100, 128, 60])
    # the counterpart, in a folder whose name says nothing
    write_eval(root, "elsewhere/run7", "no_learning", BEST, [1, 0, 1, 0, 0],
               costs=[100, 128, 80, 128, 128])
    # decoys: PIBT under another execution in a folder named as the counterpart would be;
    # the same execution on other cases; the same cases with another number of robots
    write_eval(root, f"demo/agents_010/pibt-{BEST}", "pibt", "pibt", [0, 0, 0, 0, 0])
    write_eval(root, "other/agents_010/pibt", "pibt", BEST, [0, 0, 0, 0, 0],
               instances="outputs/data/other/agents_010")
    write_eval(root, "demo/agents_020/pibt", "pibt", BEST, [0, 0, 0, 0, 0], num_agents=20)
    # the network alone: the same model under argmax + naive
    write_eval(root, "demo/agents_010/alone", "tokf_sage_k3_ctg_mixed", "paper", [1, 0, 0, 0, 0])
    table, notes = learning.comparison(learning.load_evaluations(root))
    # the network alone is a learned planner of its own too (its counterpart: PIBT, paper)
    alone_row = by_planner(table, "TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on crowds · "
                                  "argmax, naive").iloc[0]
    assert alone_row["network_alone"] == alone_row["learned"] == 0.2
    [row] = by_planner(table, "TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on crowds · "
                              "argmax, pibt").itertuples()
    assert row.setting == SPLIT and row.robots == 10 and row.cases == 5
    assert row.no_learning_dir.endswith("elsewhere/run7")
    assert row.network_alone_dir.endswith("demo/agents_010/alone")
    assert (row.learned, row.no_learning, row.network_alone) == (0.8, pytest.approx(0.4), 0.2)
    assert row.difference == pytest.approx(0.4)
    assert row.error == pytest.approx(math.sqrt(0.3 / 5)) and row.verdict == "within noise"
    # both solved: cases 0 and 2, costs 90 / 100 and 100 / 80 -> -0.10 and +0.25
    assert row.cost_cases == 2 and row.cost_change == pytest.approx(0.075)
    assert row.cost_error == pytest.approx(pd.Series([-0.1, 0.25]).std() / math.sqrt(2))
    [note] = notes  # the network alone's counterpart
    assert "PIBT's distances under `argmax, naive`" in note and "execution=paper" in note
    text = learning.markdown(table)
    assert f"### {SPLIT}" in text and "+0.400 ± 0.245" in text and "+7.5 % ± 17.5 % (2)" in text


def test_the_pairing_takes_the_counterpart_sharing_most_cases(tmp_path):
    root = tmp_path / "eval"
    write_eval(root, "a/learned", "tokf_sage_k3_ctg", "sample_pibt", [1, 1, 1, 1])
    write_eval(root, "a/few", "pibt", "sample_pibt", [0], first_case=3)
    write_eval(root, "a/most", "pibt", "sample_pibt", [1, 0, 1])
    table, _ = learning.comparison(learning.load_evaluations(root))
    [row] = table.itertuples()
    assert row.no_learning_dir.endswith("a/most") and row.cases == 3
    assert row.difference == pytest.approx(1 / 3)


def test_missing_counterparts_are_named_with_their_commands(tmp_path):
    root = tmp_path / "eval"
    for model in ("tokf_sage_k3_ctg", "cnn_only_ctg"):
        write_eval(root, f"demo/agents_010/{model}", model, "sample_pibt", [1, 1, 0])
    write_eval(root, "demo/agents_010/cnn_only_ctg-paper", "cnn_only_ctg", "paper", [0, 0, 0])
    # a paper model: under argmax + naive it is its own network alone
    write_eval(root, "demo/agents_010/tokf_sage_k3", "tokf_sage_k3", "paper", [1, 0, 0])
    write_eval(root, "demo/agents_010/pibt-paper", "pibt", "paper", [1, 1, 0])
    table, notes = learning.comparison(learning.load_evaluations(root))
    paper = by_planner(table, "TOKF-GraphSAGE (K=3) · argmax, naive").iloc[0]
    assert paper["network_alone"] == paper["learned"] == pytest.approx(1 / 3)
    assert paper["verdict"] == "within noise" and paper["difference"] == pytest.approx(-1 / 3)
    ctg = by_planner(table, "TOKF-GraphSAGE (K=3) + cost-to-go ·").iloc[0]
    assert ctg["verdict"] == "no counterpart" and pd.isna(ctg["no_learning"])
    assert len(notes) == 2
    [no_learning] = [n for n in notes if "PIBT's distances under `sample, pibt`" in n]
    # one run serves both planners of that execution
    assert "TOKF-GraphSAGE (K=3) + cost-to-go · sample, pibt" in no_learning
    assert "CNN-only + cost-to-go · sample, pibt" in no_learning
    out = (root / "demo/agents_010/pibt-sample_pibt").as_posix()
    assert no_learning.endswith(
        f"`tokf-evaluate policy=pibt execution=sample_pibt instances={SPLIT} out_dir={out}`"
    )
    [alone] = [n for n in notes if "no network alone" in n]
    assert "CNN-only" not in alone  # it has its network alone
    out = (root / "demo/agents_010/tokf_sage_k3_ctg-paper").as_posix()
    assert alone.endswith(
        f"`tokf-evaluate policy=tokf_sage_k3_ctg execution=paper instances={SPLIT} out_dir={out}`"
    )


def test_an_execution_no_preset_is_written_as_its_settings():
    execution = Execution.from_dict({**preset(BEST), "stuck_steps": 2})
    assert learning.execution_arguments(execution) == (
        "execution=paper execution.shield=pibt execution.stuck_steps=2 "
        "execution.stuck_ranking=distance execution.stuck_until_goal=true "
        "execution.give_way=true execution.swap=true execution.make_way=true"
    )
    assert learning.execution_arguments(Execution.from_dict(preset(BEST))) == f"execution={BEST}"


def test_suite_episodes_pair_per_team_size_on_their_seed_and_world(tmp_path):
    root = tmp_path / "eval"
    write_suite(root, "select_pogema/pogema_mazes/mixed-k3", "tokf_sage_k3_ctg_mixed", BEST,
                csr={48: [1, 1, 0], 64: [1, 0, 0]}, soc={48: [500, 600, 900], 64: [800, 1, 1]})
    write_suite(root, "select_pogema/pogema_mazes/pibt-k3", "pibt", BEST,
                csr={48: [1, 0, 0]}, soc={48: [550, 900, 900]})
    # seed 0 inside POGEMA: other episodes, no counterpart
    write_suite(root, "pogema_mazes/pibt", "pibt", BEST, csr={64: [1, 1, 1]},
                soc={64: [1, 1, 1]}, seed=0, simulator="pogema")
    table, notes = learning.comparison(learning.load_evaluations(root))
    learned = table[table["planner"].str.contains("fine-tuned")].set_index("robots")
    assert set(learned["setting"]) == {"pogema_mazes, seed 1, tokf's world"}
    assert learned.loc[48, "difference"] == pytest.approx(1 / 3)
    assert learned.loc[48, "cost_change"] == pytest.approx(500 / 550 - 1)  # episode 0 only
    assert learned.loc[64, "verdict"] == "no counterpart"
    [no_learning] = [n for n in notes if "PIBT's distances" in n]
    assert "(64 robots)" in no_learning
    assert (
        "suite=pogema_mazes 'suite.seeds=[1]' suite.simulator=tokf 'suite.num_agents=[64]'"
        in no_learning
    )
    assert "### pogema_mazes, seed 1, tokf's world" in learning.markdown(table)
    assert "SoC vs no learning" in learning.markdown(table)


def test_the_report_has_the_section_and_lists_what_is_missing(tmp_path):
    root = tmp_path / "eval"
    write_eval(root, "demo/agents_010/tokf_sage_k3_ctg_mixed", "tokf_sage_k3_ctg_mixed", BEST,
               [1, 1, 1, 1])
    write_eval(root, "demo/agents_010/no_learning", "no_learning", BEST, [1, 1, 0, 0])
    out = tmp_path / "report"
    text = every_page(build_report(root, tmp_path / "runs", tmp_path / "zoo", out).parent)
    section = text.split("## Learning vs no learning")[1].split("\n## ")[0]
    assert f"### {SPLIT}" in section and "+0.500 ± 0.289" in section
    missing = (out / "learning.md").read_text().split("## Not on this page")[1]
    assert "no network alone (argmax, naive)" in missing
    assert "policy=tokf_sage_k3_ctg_mixed execution=paper" in missing
    written = pd.read_csv(out / "learning_vs_no_learning.csv")
    assert written["difference"].tolist() == [0.5]
    empty = build_report(tmp_path / "none", tmp_path / "runs", tmp_path / "zoo", tmp_path / "r")
    assert "learning vs no learning: no learned planner" in every_page(empty.parent)


def test_splits_of_one_dataset_share_one_command(tmp_path):
    root = tmp_path / "eval"
    for split, agents in (("agents_010", 10), ("agents_020", 20)):
        write_eval(root, f"demo/{split}/tokf_sage_k3_ctg", "tokf_sage_k3_ctg", "sample_pibt",
                   [1, 0], instances=f"outputs/data/demo/{split}", num_agents=agents)
        write_eval(root, f"demo/{split}/tokf_sage_k3_ctg-paper", "tokf_sage_k3_ctg", "paper",
                   [0, 0], instances=f"outputs/data/demo/{split}", num_agents=agents)
        write_eval(root, f"demo/{split}/pibt-paper", "pibt", "paper", [1, 1],
                   instances=f"outputs/data/demo/{split}", num_agents=agents)
    _, notes = learning.comparison(learning.load_evaluations(root))
    [note] = notes
    assert "on outputs/data/demo/agents_010 (10 robots); outputs/data/demo/agents_020 (20" in note
    out = (root / "demo").as_posix()
    assert note.endswith(
        "`tokf-evaluate -m policy=pibt execution=sample_pibt +split=agents_010,agents_020 "
        f"'instances=outputs/data/demo/${{split}}' 'out_dir={out}/${{split}}/pibt-sample_pibt'`"
    )


def test_lifelong_runs_pair_on_throughput(tmp_path):
    root = tmp_path / "eval"
    for folder, policy, values in (
        ("lmapf/learned", "tokf_sage_k3_ctg_mixed", [1.5, 2.0, 2.5]),
        ("lmapf/pibt", "pibt", [1.0, 2.0, 2.0]),
    ):
        columns = {"case_id": [f"wh-n64-s{i}" for i in range(3)], "num_agents": 64,
                   "seed": [0, 1, 2], "success": False, "flowtime": 0}
        summary = {"policy": policy, "suite": "pogema_lmapf_random", "simulator": "pogema",
                   "execution": settings(BEST)}
        write_lifelong(root / folder, columns, values, summary)
    table, notes = learning.comparison(learning.load_evaluations(root))
    [row] = table.itertuples()
    # differences 0.5, 0, 0.5: mean 1/3, sd sqrt(1/12)
    assert row.measure == "throughput" and row.difference == pytest.approx(1 / 3)
    assert row.error == pytest.approx(math.sqrt(1 / 12) / math.sqrt(3))
    assert row.cost_cases == 0 and pd.isna(row.cost_change)
    assert row.setting == "pogema_lmapf_random, seeds 0-2"
    [alone] = notes  # seeds other than the suite's own (seed 0) are named in the command
    assert "suite=pogema_lmapf_random 'suite.seeds=[0,1,2]' 'suite.num_agents=[64]'" in alone
    text = learning.markdown(table)
    assert "| throughput |" in text and "cost vs no learning" in text


def test_lifelong_runs_on_a_split_never_pair_with_one_shot_runs_of_its_cases(tmp_path):
    root = tmp_path / "eval"
    write_eval(root, "demo/agents_010/pibt", "pibt", "pibt", [1, 0, 1])  # one-shot
    for folder, policy, values in (
        ("demo-lifelong/agents_010/learned", "tokf_sage_k3_ctg_mixed", [2.5, 2.0, 3.0]),
        ("demo-lifelong/agents_010/pibt", "pibt", [2.0, 2.0, 2.5]),
    ):
        columns = {"case_id": [f"case-{i}" for i in range(3)], "num_agents": 10}
        summary = {"policy": policy, "instances": SPLIT, "mode": "lifelong", "max_steps": 128,
                   "tasks_seed": 0, "execution": settings("pibt")}
        write_lifelong(root / folder, columns, values, summary)
    table, notes = learning.comparison(learning.load_evaluations(root))
    [row] = table.itertuples()
    assert row.measure == "throughput" and row.difference == pytest.approx(1 / 3)
    assert row.setting == f"{SPLIT} (lifelong, 128 steps, tasks seed 0)"
    [alone] = notes  # its network alone: the command runs it lifelong too
    assert f"mode=lifelong instances={SPLIT} max_steps=128 tasks.seed=0" in alone
