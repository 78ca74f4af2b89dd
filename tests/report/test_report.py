"""The report: tables from hand-made results with known answers, and every file it writes."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pandas as pd
import pytest

from tokf.report import results
from tokf.report.report import build_report, every_page
from tokf.rollout.evaluate import RESULT_COLUMNS

# success per case for (method, num_agents); flowtime_opt is 100, flowtime 100 + extra.
OUTCOMES = {
    ("tokf_sage_k3", 10): [1, 1, 1, 1],
    ("tokf_sage_k3", 20): [1, 1, 1, 0],
    ("sage_k3", 10): [1, 1, 1, 0],
    ("sage_k3", 20): [1, 1, 0, 0],
    ("orca", 10): [1, 0, 0, 0],
    ("orca", 20): [0, 0, 0, 0],
}


def write_eval(
    root: Path,
    data: str,
    split: str,
    method: str,
    successes,
    extra: int = 10,
    height: int = 20,
    latched=None,
    protocol: str = "tokf",
) -> None:
    folder = root / data / split / method
    folder.mkdir(parents=True)
    num_agents = int(split.split("_")[1])
    with open(folder / "results.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=RESULT_COLUMNS)
        writer.writeheader()
        for index, success in enumerate(successes):
            writer.writerow(
                {
                    "case_id": f"{split}-{index}",
                    "map": f"m{index}",
                    "height": height,
                    "width": height,
                    "num_agents": num_agents,
                    "success": bool(success),
                    "flowtime": 100 + extra * (index + 1),
                    "flowtime_opt": 100,
                    "makespan": 20,
                    "makespan_opt": 15,
                    "shielded_moves": 0,
                    "runtime_s": 0.1,
                    "agents_on_goal": num_agents if success else num_agents - 1,
                    "deadlock": False,
                    "max_steps": 45,
                    "expert_solved": True,
                    "success_latched": bool(success if latched is None else latched[index]),
                    "flowtime_latched": 90 + extra * (index + 1),
                    "protocol": protocol,
                }
            )
    (folder / "summary.json").write_text(json.dumps({"policy": method}))


@pytest.fixture
def eval_dir(tmp_path) -> Path:
    root = tmp_path / "eval"
    for (method, num_agents), successes in OUTCOMES.items():
        write_eval(root, "gen_agents", f"agents_{num_agents:03d}", method, successes)
    return root


def write_run(
    runs: Path,
    name: str,
    thetas: list[tuple[float, float]] | None,
    epoch_s: float,
    val: list[float],
) -> None:
    (runs / name / "csv").mkdir(parents=True)
    rows = []
    for epoch, success in enumerate(val):
        rows.append({"epoch": epoch, "step": epoch, "val/success_rate": success})
        row = {"epoch": epoch, "step": epoch, "time/epoch_s": epoch_s + epoch}
        if thetas:
            row["theta/layer0/theta_towards"], row["theta/layer0/theta_backwards"] = thetas[epoch]
        rows.append(row)
    pd.DataFrame(rows).to_csv(runs / name / "csv" / "metrics.csv", index=False)
    model = {"graph": name.split("-")[1], "theta_towards": 0.5, "theta_backwards": 0.5}
    (runs / name / "csv" / "hparams.yaml").write_text(json.dumps({"model": model}))
    (runs / name / "run.json").write_text(json.dumps({"train_time_s": 3 * epoch_s}))


def test_success_rate_and_flowtime_increase_match_hand_computation(eval_dir):
    summary = results.by_num_agents(results.load_evaluations(eval_dir, "gen_agents"))
    row = summary.set_index(["method", "num_agents"]).loc[("sage_k3", 20)]
    assert row["success_rate"] == 0.5
    # successful cases 0 and 1: increases 0.10 and 0.20; over all four: 0.10 ... 0.40
    assert row["flowtime_increase"] == pytest.approx(0.15)
    assert row["flowtime_increase_all"] == pytest.approx(0.25)
    orca_20 = summary.set_index(["method", "num_agents"]).loc[("orca", 20)]
    assert orca_20["success_rate"] == 0 and pd.isna(orca_20["flowtime_increase"])


def test_decrease_rate_is_relative_to_the_training_setting(eval_dir):
    summary = results.by_num_agents(results.load_evaluations(eval_dir, "gen_agents"))
    rates = results.decrease_rate(summary, "num_agents", 10)
    assert rates.loc["tokf_sage_k3", 20] == pytest.approx(25.0)  # 1.0 -> 0.75
    assert rates.loc["sage_k3", 20] == pytest.approx(100 * (0.75 - 0.5) / 0.75)
    assert rates.loc["tokf_sage_k3", 10] == 0
    assert list(rates.index) == ["orca", "sage_k3", "tokf_sage_k3"]  # the paper's order


def test_comparison_table_has_sr_then_fi_columns_per_agent_count(eval_dir):
    summary = results.by_num_agents(results.load_evaluations(eval_dir, "gen_agents"))
    table = results.comparison_table(summary)
    assert list(table.columns) == [
        "SR 10",
        "SR 20",
        "FI 10",
        "FI 20",
        "FI opt 10",
        "FI opt 20",
        "on goal 10",
        "on goal 20",
    ]
    # orca at 10 robots: one success, three cases with one robot short of its goal
    assert table.loc["orca", "on goal 10"] == pytest.approx((1 + 3 * 0.9) / 4)
    assert table.loc["tokf_sage_k3", "SR 20"] == 0.75


def test_run_names_map_to_shipped_names():
    assert results.run_method("cpu-tokf_sage-k3", "cpu") == "tokf_sage_k3"
    assert results.run_method("cpu-none-k1", "cpu") == "cnn_only"
    assert results.run_method("paper-gso-k3", "cpu") is None
    assert results.run_method("cpu-ablation-weighted-all", "cpu") is None


def test_build_report_writes_figures_tables_and_readme(eval_dir, tmp_path):
    runs = tmp_path / "runs"
    write_run(runs, "cpu-tokf_sage-k3", [(0.6, 0.4), (0.7, 0.3), (0.8, 0.2)], 10.0, [0.1, 0.2, 0.3])
    write_run(runs, "cpu-sage-k3", None, 20.0, [0.1, 0.15, 0.2])
    write_eval(tmp_path / "eval", "gen_size", "size_20", "tokf_sage_k3", [1, 1, 1, 1])
    write_eval(tmp_path / "eval", "gen_size", "size_30", "tokf_sage_k3", [1, 1, 1, 0], height=30)
    out = tmp_path / "report"
    readme = build_report(eval_dir, runs, tmp_path / "no-zoo", out)
    for stem in (
        "fig5_success_rate",
        "fig6_flowtime_increase",
        "fig7_validation_success_rate",
        "fig8_training_time",
        "fig9_decrease_rate",
    ):
        assert (out / f"{stem}.png").stat().st_size > 1000
        assert (out / f"{stem}.svg").read_text().lstrip().startswith("<?xml")
    for stem in ("table_comparison", "table1_theta", "table2_decrease_rate_by_size"):
        assert (out / f"{stem}.csv").is_file() and (out / f"{stem}.md").is_file()
    thetas = pd.read_csv(out / "table1_theta.csv", index_col=0)
    assert thetas.loc["TOKF-GraphSAGE (K=3)", "mid towards"] == 0.7
    assert thetas.loc["TOKF-GraphSAGE (K=3)", "end backwards"] == 0.2
    sizes = pd.read_csv(out / "table2_decrease_rate_by_size.csv", index_col=0)
    assert sizes.loc["TOKF-GraphSAGE (K=3)", "30x30"] == pytest.approx(25.0)
    assert sizes.loc["paper: TOKF (K=3)", "30x30"] == 3.14
    text = every_page(readme.parent)
    assert "TOKF >= GraphSAGE at K=3: mean SR over 10-20 robots: **holds** (0.875 vs 0.625)" in text
    assert "GNNs beat discrete-ORCA" in text and "**holds**" in text
    assert "theta_towards > theta_backwards after training: **holds**" in text
    assert "TOKF/GraphSAGE (K=3) time per epoch: ours 0.52" in text  # medians 11 s vs 21 s
    assert "ablations: no cpu-ablation-*" in text  # listed as missing, not silently absent


def test_report_of_nothing_lists_what_is_missing(tmp_path):
    readme = build_report(tmp_path / "eval", tmp_path / "runs", tmp_path / "zoo", tmp_path / "r")
    text = every_page(readme.parent)
    assert "Figs 5, 6: no evaluation" in text and "Fig 9: no evaluation" in text
    assert "Table 1: no TOKF training history" in text


def test_ablation_runs_are_tabled_by_what_and_value(tmp_path):
    for value, best in (("all", 0.25), ("last", 0.31)):
        folder = tmp_path / f"cpu-ablation-weighted-{value}"
        folder.mkdir()
        (folder / "run.json").write_text(
            json.dumps({"best_val_success_rate": best, "epochs": 7, "train_time_s": 60.0})
        )
    (tmp_path / "cpu-tokf_sage-k3").mkdir()  # not an ablation
    table = results.load_ablations(tmp_path, "cpu").set_index(["ablation", "value"])
    assert table.loc[("weighted", "last"), "best_val_success_rate"] == 0.31
    assert len(table) == 2


def test_fig9_uses_lis_sets_with_latched_success(eval_dir, tmp_path):
    # Strictly, nobody succeeds at 20 robots; latched, 3 of 4 do: Li's protocol counts latched.
    for method in ("tokf_sage_k3", "pibt"):
        write_eval(eval_dir, "li_agents", "agents_010", method, [1, 1, 1, 1], protocol="li")
        write_eval(eval_dir, "li_agents", "agents_020", method, [0, 0, 0, 0],
                   latched=[1, 1, 1, 0], protocol="li")
    out = tmp_path / "report"
    text = every_page(build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out).parent)
    assert "Set `li_agents`, protocol `li`" in text
    rates = pd.read_csv(out / "fig9_success_rate.csv", index_col=0)
    assert rates.loc["TOKF-GraphSAGE (K=3)", "20"] == pytest.approx(0.75)
    decrease = pd.read_csv(out / "fig9_decrease_rate.csv", index_col=0)
    assert decrease.loc["TOKF-GraphSAGE (K=3)", "20"] == pytest.approx(25.0)
    assert "PIBT (greedy, nothing learned)" in decrease.index


def test_pogema_suites_are_tabled_beside_the_published_rows(eval_dir, tmp_path):
    folder = eval_dir / "pogema_random" / "pibt"
    folder.mkdir(parents=True)
    pd.DataFrame(
        [
            {"method": "pibt (argmax, pibt)", "num_agents": 8, "episodes": 2, "CSR": 1.0,
             "ISR": 1.0, "SoC": 100},
            {"method": "SCRIMP", "num_agents": 8, "episodes": 2, "CSR": 0.5, "ISR": 0.9,
             "SoC": 120},
        ]
    ).to_csv(folder / "suite.csv", index=False)
    # A selection run in tokf's world is not a run inside POGEMA: left out of the table.
    selection = eval_dir / "pogema_random" / "selection"
    selection.mkdir()
    pd.DataFrame(
        [{"method": "tokf (sample, pibt)", "num_agents": 8, "episodes": 2, "CSR": 1.0,
          "ISR": 1.0, "SoC": 90}]
    ).to_csv(selection / "suite.csv", index=False)
    (selection / "summary.json").write_text(json.dumps({"simulator": "tokf"}))
    out = tmp_path / "report"
    text = every_page(build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out).parent)
    assert "### pogema_random: CSR" in text
    table = pd.read_csv(out / "pogema_random_csr.csv", index_col=0)
    # a suite's "<policy> (<execution>)" named as every table names it; published rows as they are
    assert table.index.tolist() == ["PIBT (greedy, nothing learned) · argmax, pibt", "SCRIMP"]
    assert pd.read_csv(out / "pogema_random_soc.csv", index_col=0).loc["SCRIMP", "8"] == 120


def test_lifelong_suites_are_tabled_and_plotted_by_throughput(eval_dir, tmp_path):
    folder = eval_dir / "pogema_lmapf_random" / "pibt"
    folder.mkdir(parents=True)
    rows = [
        {"method": "pibt (argmax, pibt)", "num_agents": n, "episodes": 2, "throughput": t}
        for n, t in ((8, 0.6), (16, 1.1))
    ] + [
        {"method": "RHCR", "num_agents": n, "episodes": 2, "throughput": t}
        for n, t in ((8, 0.62), (16, 1.25))
    ]
    pd.DataFrame(rows).to_csv(folder / "suite.csv", index=False)
    (folder / "summary.json").write_text(json.dumps({"simulator": "pogema", "mode": "lifelong"}))
    out = tmp_path / "report"
    text = every_page(build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out).parent)
    section = text.split("## POGEMA lifelong suites")[1]
    assert "### pogema_lmapf_random: throughput" in section
    assert "pogema_lmapf_random" not in text.split("## POGEMA lifelong suites")[0]  # not MAPF
    table = pd.read_csv(out / "pogema_lmapf_random_throughput.csv", index_col=0)
    assert table.index.tolist() == ["PIBT (greedy, nothing learned) · argmax, pibt", "RHCR"]
    assert table.loc["RHCR", "16"] == 1.25
    assert (out / "pogema_lmapf_random_throughput.png").is_file()
    # A run in tokf's world on the same episodes is tabled too, marked as such.
    replay = eval_dir / "pogema_lmapf_random" / "rhcr-tokf"
    replay.mkdir()
    pd.DataFrame(
        [{"method": "rhcr", "num_agents": 8, "episodes": 2, "throughput": 0.63},
         {"method": "RHCR", "num_agents": 8, "episodes": 2, "throughput": 0.62}]
    ).to_csv(replay / "suite.csv", index=False)  # fmt: skip
    (replay / "summary.json").write_text(json.dumps({"simulator": "tokf", "mode": "lifelong"}))
    build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out)
    table = pd.read_csv(out / "pogema_lmapf_random_throughput.csv", index_col=0)
    assert table.index.tolist() == [
        "PIBT (greedy, nothing learned) · argmax, pibt",
        "tokf's RHCR (windowed PBS, centralized) · tokf world",
        "RHCR",
    ]
    # A run not finished yet (its files are written after every batch) says how far it got.
    (replay / "summary.json").write_text(
        json.dumps({"simulator": "tokf", "complete": False, "cases": 3, "episodes": 12})
    )
    build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out)
    table = pd.read_csv(out / "pogema_lmapf_random_throughput.csv", index_col=0)
    assert table.index[1] == (
        "tokf's RHCR (windowed PBS, centralized) · tokf world · 3 of 12 episodes"
    )


def test_pogema_selection_runs_are_tabled_apart(eval_dir, tmp_path):
    for k, csr in ((1, 0.5), (2, 0.75)):
        folder = eval_dir / "select_pogema" / "pogema_mazes" / f"mixed-k{k}"
        folder.mkdir(parents=True)
        pd.DataFrame(
            [{"method": f"mixed (unstuck {k})", "num_agents": 64, "episodes": 4, "CSR": csr,
              "ISR": 0.9, "SoC": 2000 + k}]
        ).to_csv(folder / "suite.csv", index=False)
        (folder / "summary.json").write_text(json.dumps({"simulator": "tokf"}))
    out = tmp_path / "report"
    text = every_page(build_report(eval_dir, tmp_path / "runs", tmp_path / "zoo", out).parent)
    section = text.split("## Execution settings, chosen on POGEMA's seed-1 episodes")[1]
    assert "### pogema_mazes: CSR" in section and "### pogema_mazes: SoC" in section
    table = pd.read_csv(out / "select_pogema_mazes_csr.csv", index_col=0)
    assert table["64"].to_dict() == {"mixed · unstuck 1": 0.5, "mixed · unstuck 2": 0.75}
    assert "## POGEMA suites" not in text  # selection runs are not test runs


def test_lever_study_is_tabled_per_planner_and_execution(eval_dir, tmp_path):
    root = eval_dir
    write_eval(root, "gen_agents", "agents_010", "pibt", [1, 1, 1, 1], extra=8)
    write_eval(root, "levers", "agents_010", "tokf_sage_k3_ctg-sampled_pibt", [1, 1, 0, 1], extra=4)
    write_eval(root, "levers", "agents_010", "tokf_sage_k3_ctg-paper", [1, 0, 0, 0], extra=2)
    readme = build_report(root, tmp_path / "runs", tmp_path / "zoo", tmp_path / "report")
    section = every_page(readme.parent).split("## Levers")[1].split("\n## ")[0]
    lines = {line.split("|")[1].strip() + "/" + line.split("|")[2].strip(): line
             for line in section.splitlines() if line.startswith("| ") and "---" not in line}
    # flowtime increase over the successful cases: extras 4, 8, 16 of 100 -> mean 0.093
    # planners by their model's name; executions by the folder's preset where the results
    # do not record one (these hand-made ones do not)
    ctg = "TOKF-GraphSAGE (K=3) + cost-to-go"
    assert "0.75 / 0.093" in lines[f"{ctg}/sampled_pibt"]
    assert "0.25 / 0.020" in lines[f"{ctg}/paper"]
    assert "1.00 / 0.200" in lines["PIBT (greedy, nothing learned)/pibt"]  # 8, 16, 24, 32 -> 0.2
    assert (tmp_path / "report" / "levers.csv").is_file()


def test_execution_selection_is_tabled_per_setting(eval_dir, tmp_path):
    root = eval_dir
    write_eval(root, "select", "valid_040", "tokf_sage_k3_ctg-k3-t3.0", [1, 1, 1, 0], extra=4)
    write_eval(root, "select", "valid_010", "tokf_sage_k3_ctg-k3-t3.0", [1, 1, 1, 1], extra=2)
    readme = build_report(root, tmp_path / "runs", tmp_path / "zoo", tmp_path / "report")
    section = every_page(readme.parent).split("## Execution parameters")[1].split("\n## ")[0]
    row = next(line for line in section.splitlines() if "cost-to-go · k3-t3.0" in line)
    # 10 robots: extras 2, 4, 6, 8 -> 0.05; 40 robots: 4, 8, 12 of the successful -> 0.08
    assert row.split("|")[2:4] == [" 1.00 / 0.050 ", " 0.75 / 0.080 "]


def test_seeds_give_mean_and_spread_and_claims_judged_against_it(eval_dir, tmp_path):
    root = eval_dir
    # TOKF K=3: seeds at 1.0, 1.0, 0.75; GraphSAGE K=3: 0.25, 0.25, 0.5 -> a clear gap.
    # K=1 of both: the same successes as K=3 of GraphSAGE, so TOKF K=1 vs GraphSAGE K=1 ties.
    runs = {
        "cpu-tokf_sage-k3": ([1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 1, 0]),
        "cpu-sage-k3": ([1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 0, 0]),
        "cpu-tokf_sage-k1": ([1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 0, 0]),
        "cpu-sage-k1": ([1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 0, 0]),
        # TOKF K=2: 0.75, 1.0, 0.5 -> clear of K=1 (0.33), within noise of K=3 (0.92).
        "cpu-tokf_sage-k2": ([1, 1, 1, 0], [1, 1, 1, 1], [1, 1, 0, 0]),
        # CNN-only: as GraphSAGE K=3, so TOKF K=3 is clear of it and GraphSAGE K=3 ties.
        "cpu-none-k1": ([1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 0, 0]),
    }
    for run, per_seed in runs.items():
        for seed, successes in enumerate(per_seed):
            write_eval(root, "seeds", "test_010", f"{run}-seed{seed}-sampled", successes)
    write_eval(root, "seeds", "test_010", "cpu-tokf_sage-k3-seed0-paper", [1, 0, 1, 0])

    per_seed = results.by_seed(results.load_evaluations(root, "seeds"))
    methods = {"tokf_sage_k3", "sage_k3", "tokf_sage_k1", "sage_k1", "tokf_sage_k2", "cnn_only"}
    assert set(per_seed["method"]) == methods
    spread = results.over_seeds(per_seed).set_index(["method", "execution"])
    tokf = spread.loc[("tokf_sage_k3", "sampled")]
    assert tokf["seeds"] == 3 and tokf["success_rate_mean"] == pytest.approx(11 / 12)
    assert tokf["success_rate_std"] == pytest.approx(pd.Series([1, 1, 0.75]).std())
    assert spread.loc[("tokf_sage_k3", "paper"), "seeds"] == 1

    readme = build_report(root, tmp_path / "runs", tmp_path / "zoo", tmp_path / "report")
    section = every_page(readme.parent).split("## Seeds")[1].split("\n## ")[0]
    assert "0.917 ± 0.144" in section and "(3)" in section
    assert "- sampled: TOKF vs GraphSAGE at K=3: higher" in section
    assert "- sampled: TOKF vs GraphSAGE at K=1: within seed noise (success rate +0.000" in section
    assert "- sampled: TOKF, K=3 vs K=1: higher" in section
    assert "- sampled: GraphSAGE, K=3 vs K=1: within seed noise" in section
    assert "- sampled: TOKF, K=2 vs K=1: higher" in section
    assert "- sampled: TOKF, K=3 vs K=2: within seed noise" in section
    assert "- sampled: TOKF (K=3) vs CNN-only: higher (success rate +0.583" in section
    assert "- sampled: GraphSAGE (K=3) vs CNN-only: within seed noise (success rate +0.0" in section
    assert "GraphSAGE, K=2" not in section and "GraphSAGE, K=3 vs K=2" not in section
    assert "- paper: TOKF vs GraphSAGE" not in section  # GraphSAGE has no argmax runs
    assert (tmp_path / "report" / "seeds.csv").is_file()
    assert (tmp_path / "report" / "seeds_per_run.csv").is_file()

    # Without evaluations, the committed table (what seeds_per_run.csv holds) stands in.
    committed = tmp_path / "docs" / "seeds_per_run.csv"
    committed.parent.mkdir()
    (tmp_path / "report" / "seeds_per_run.csv").rename(committed)
    zoo = tmp_path / "zoo"
    shipped = build_report(
        tmp_path / "none", tmp_path / "runs", zoo, tmp_path / "shipped", seeds_csv=committed
    )
    shipped_section = every_page(shipped.parent).split("## Seeds")[1].split("\n## ")[0]
    assert "0.917 ± 0.144" in shipped_section and "the committed table" in shipped_section
    assert "- sampled: TOKF vs GraphSAGE at K=3: higher" in shipped_section
    # A later session evaluates one more seed and re-measures one: both join the shipped rows.
    later = tmp_path / "later"
    write_eval(later, "seeds", "test_010", "cpu-tokf_sage-k3-seed3-sampled", [1, 1, 1, 1])
    write_eval(later, "seeds", "test_010", "cpu-tokf_sage-k3-seed2-sampled", [1, 1, 1, 1])
    joined = build_report(later, tmp_path / "runs", zoo, tmp_path / "joined", seeds_csv=committed)
    joined_section = every_page(joined.parent).split("## Seeds")[1].split("\n## ")[0]
    assert "1.000 ± 0.000" in joined_section and "(4)" in joined_section  # seeds 0-3, all 1.0
    assert "evaluations under" in joined_section and "the committed table" in joined_section
