"""Every sweep file composes with its command, and its grid names things that exist."""

from __future__ import annotations

import json
from itertools import product
from pathlib import Path

import pytest
import yaml
from support import REPO, run

from tokf.report.results import METHODS
from tokf.rollout.execution import Execution, preset

SWEEPS = REPO / "sweeps"
TRAINING = [
    "zoo",
    "zoo_ctg",
    "fig7",
    "fig8",
    "table1",
    "ablation_num_samples",
    "ablation_theta_init",
    "ablation_weighting",
    "seeds",
    "comm_dense",
    "comm_mazes",
]
EVALUATION = ["fig5_6", "no_learning", "fig9", "table2", "levers", "scale", "dense"]
SUITES = ["pogema_no_learning"]
BEST = "tokf_sage_k3_ctg_mixed"  # tokf.rollout.policy.BEST_MODEL: no_learning runs its execution


def composed(command: str, name: str) -> dict:
    """The job's config with its ``hydra`` node, as the command composes it."""
    result = run(command, "--config-dir", str(SWEEPS), "--config-name", name, "--cfg", "all")
    assert result.returncode == 0, result.stderr[-2000:]
    return yaml.safe_load(result.stdout)


def test_every_sweep_file_is_listed_here():
    files = {p.stem for p in SWEEPS.glob("*.yaml")} - {"train_base"}
    selection = {"execution_select", "pogema_select"}
    # Each evaluates its own training sweep's runs.
    studies = {"seeds_eval", "comm_dense_eval", "comm_mazes_eval"}
    assert files == set(TRAINING) | set(EVALUATION) | set(SUITES) | studies | selection


def test_execution_parameters_are_selected_on_validation_maps():
    job = composed("tokf-evaluate", "execution_select")
    grid = job["hydra"]["sweeper"]["grid_params"]
    data = yaml.safe_load((REPO / "conf" / "data" / f"{job['eval_data']}.yaml").read_text())
    splits = grid["split"].split(",")
    assert set(splits) <= set(data["splits"]) and all(s.startswith("valid") for s in splits)
    assert job["execution"]["shield"] == "pibt" and job["execution"]["action_selection"] == "argmax"
    assert {"execution.stuck_steps", "execution.temperature"} <= set(grid)
    assert "${execution.stuck_steps}" in job["out_dir"] and "${split}" in job["out_dir"]


def test_pogema_settings_are_selected_on_episodes_no_test_run_sees():
    job = composed("tokf-evaluate", "pogema_select")
    grid = job["hydra"]["sweeper"]["grid_params"]
    suites = grid["suite"].split(",")
    assert set(suites) == {"pogema_random", "pogema_mazes"}
    for name in suites:  # the test episodes are each suite's own seeds
        tested = yaml.safe_load((REPO / "conf" / "suite" / f"{name}.yaml").read_text())["seeds"]
        assert not set(job["suite"]["seeds"]) & set(tested)
    assert job["suite"]["simulator"] == "tokf" and "execution.stuck_steps" in grid
    assert "${execution.stuck_steps}" in job["out_dir"] and "${suite.name}" in job["out_dir"]
    assert job["out_dir"].startswith("outputs/eval/select_pogema/")  # where the report reads


def trained_runs(train: dict, prefix: str) -> list[str]:
    """The run names a seeded training sweep's zipped lists make, in order."""
    lists = train["hydra"]["sweeper"]["list_params"]
    graphs = [
        yaml.safe_load((REPO / "conf" / "model" / f"{m}.yaml").read_text())["graph"]
        for m in lists["model"]
    ]
    return [
        f"{prefix}-{g}-k{k}-seed{s}" for g, k, s in zip(graphs, lists["model.hops"], lists["seed"])
    ]


def evaluated_runs(evaluate: dict, prefix: str) -> set[str]:
    """The run names a seeded evaluation sweep reads (its graph/hops lists x train seeds)."""
    lists, grid = (evaluate["hydra"]["sweeper"][k] for k in ("list_params", "grid_params"))
    return {
        f"{prefix}-{g}-k{k}-seed{s}"
        for g, k in zip(lists["graph"], lists["hops"])
        for s in str(grid["train_seed"]).split(",")
    }


def test_the_seeds_evaluation_reads_every_run_the_seeds_sweep_trains():
    train = composed("tokf-train", "seeds")
    evaluate = composed("tokf-evaluate", "seeds_eval")
    runs = trained_runs(train, "cpu")
    trained = set(runs)
    assert len(runs) == len(trained)
    # The claims' runs (TOKF and GraphSAGE, every K and seed) come before the context's.
    claims = [r for r in runs if "-tokf_sage-" in r or "-sage-" in r]
    assert runs[: len(claims)] == claims and len(claims) == 18
    assert train["run_name"].endswith("-seed${seed}")
    assert train["execution"]["action_selection"] == "sample" and train["recipe_suffix"] == ""
    e_grid = evaluate["hydra"]["sweeper"]["grid_params"]
    assert evaluated_runs(evaluate, "cpu") == trained and len(trained) == 24
    assert evaluate["run"] == "${experiment}-${graph}-k${hops}-seed${train_seed}"
    assert set(e_grid["execution"].split(",")) == {"paper", "sample"}
    out_dir = evaluate["out_dir"]
    assert "${run}" in out_dir and "${hydra:runtime.choices.execution}" in out_dir


def test_the_communication_study_evaluates_every_run_beside_its_no_learning_row():
    train = composed("tokf-train", "comm_dense")
    evaluate = composed("tokf-evaluate", "comm_dense_eval")
    runs = trained_runs(train, "comm_dense")
    trained = set(runs)
    assert len(trained) == len(runs) == 15  # 5 families x 3 seeds
    assert {run.split("-")[1] for run in runs} == {"tokf_sage", "sage", "gso", "gat", "none"}
    # Alike but for the family: from scratch, no online expert, the cost-to-go channel.
    assert train["init_from"] is None and train["online_expert"] is False
    assert train["world"]["cost_to_go"] is True and train["data_name"] == "dense_train"
    e_grid = evaluate["hydra"]["sweeper"]["grid_params"]
    assert evaluated_runs(evaluate, "comm_dense") == trained
    assert evaluate["run"] == "comm_dense-${graph}-k${hops}-seed${train_seed}"
    assert evaluate["out_dir"].startswith("outputs/eval/comm_dense/${split}/${run}-")
    # Under the dense planner's execution, on the test splits sweeps/dense.yaml runs no_learning
    # under it too (the report's counterpart rows).
    (execution,) = str(e_grid["execution"]).split(",")
    assert Execution.from_dict(preset(execution)) == card_execution("tokf_sage_k3_ctg_dense_all")
    dense = composed("tokf-evaluate", "dense")["hydra"]["sweeper"]
    assert set(e_grid["split"].split(",")) == set(dense["grid_params"]["split"].split(","))
    dense_lists = dense["list_params"]
    assert ("no_learning", execution) in set(zip(dense_lists["policy"], dense_lists["execution"]))


def test_the_mazes_communication_study_trains_and_evaluates_alike_off_the_test_episodes():
    train = composed("tokf-train", "comm_mazes")
    evaluate = composed("tokf-evaluate", "comm_mazes_eval")
    runs = trained_runs(train, "comm_mazes")
    assert len(set(runs)) == len(runs) == 15  # 5 families x 3 seeds
    assert evaluated_runs(evaluate, "comm_mazes") == set(runs)
    assert train["init_from"] is None and train["online_expert"] is False
    assert train["world"]["cost_to_go"] is True and train["data_name"] == "maze_crowds_lns"
    # Validated (the checkpoint chosen) under the execution the evaluation runs.
    assert Execution.from_dict(train["execution"]) == Execution.from_dict(evaluate["execution"])
    assert evaluate["execution"]["repair_after"] and not evaluate["execution"]["distance_weight"]
    assert evaluate["suite"]["name"] == "pogema_mazes" and evaluate["suite"]["simulator"] == "tokf"
    tested = yaml.safe_load((REPO / "conf" / "suite" / "pogema_mazes.yaml").read_text())["seeds"]
    assert not set(evaluate["suite"]["seeds"]) & set(tested)
    folder = "outputs/eval/comm_mazes/pogema_mazes_1-4/"
    assert evaluate["out_dir"] == folder + "${run}-${hydra:runtime.choices.execution}"
    # Its no-learning row (the header's second command) lands beside the runs, under the same
    # execution.
    header = (SWEEPS / "comm_mazes_eval.yaml").read_text()
    preset_name = evaluate["hydra"]["runtime"]["choices"]["execution"]
    assert f"policy=no_learning out_dir={folder}no_learning-{preset_name}" in header


@pytest.mark.parametrize("name", TRAINING)
def test_training_sweeps_name_real_models_and_distinct_runs(name):
    job = composed("tokf-train", name)
    sweeper = job["hydra"]["sweeper"]
    assert sweeper["_target_"].endswith("ListSweeper")
    lists = sweeper["list_params"]
    if lists:
        lengths = {len(values) for values in lists.values()}
        assert len(lengths) == 1, f"{name}: zipped lists of different lengths {lists}"
        models = set(lists.get("model", []))
    else:
        models = set(str(sweeper["grid_params"]["model"]).split(","))
    assert models <= {p.stem for p in (REPO / "conf" / "model").glob("*.yaml")}
    assert job["threads"] == 1 and job["resume"] == "auto"
    if name.startswith("ablation"):
        # ablation runs must not land in (and resume) the zoo's run folders
        assert "ablation" in job["run_name"]


def sweep_jobs(job: dict) -> list[dict]:
    """The overrides of each job a list-sweeper file launches: its grid's product, times its
    zipped lists' rows, then every job again with each ablative row's keys replaced."""
    sweeper = job["hydra"]["sweeper"]
    grid = {
        key: [yaml.safe_load(v) for v in str(values).split(",")]
        for key, values in (sweeper.get("grid_params") or {}).items()
    }
    lists = sweeper.get("list_params") or {}
    rows = [dict(zip(lists, values)) for values in zip(*lists.values())] or [{}]
    jobs = [{**dict(zip(grid, combo)), **row} for combo in product(*grid.values()) for row in rows]
    return jobs + [
        {**j, **ablative} for ablative in sweeper.get("ablative_params") or [] for j in jobs
    ]


def card_execution(name: str) -> Execution:
    return Execution.from_dict(
        json.loads((REPO / "tokf" / "zoo" / f"{name}.json").read_text())["execution"]
    )


def job_execution(job: dict, overrides: dict) -> tuple[str, str | None]:
    """``(policy, the execution's label)`` one job runs with (None: the planner plans its own
    moves), as ``tokf.load_policy`` builds it: the preset over the policy's own execution,
    then each ``execution.<key>``."""
    policy = str(overrides.get("policy", job["policy"]))
    if policy in ("expert", "orca", "rhcr"):  # planners of their own moves
        return policy, None
    name = overrides.get("execution", job["hydra"]["runtime"]["choices"]["execution"])
    own = {"pibt": Execution(shield="pibt"), "no_learning": card_execution(BEST)}
    execution = (own[policy] if policy in own else card_execution(policy)).override(
        None if name == "default" else name
    )
    keys = {k.split(".", 1)[1]: v for k, v in overrides.items() if k.startswith("execution.")}
    return policy, execution.override(keys).label()


def policies_of(job: dict) -> set[str]:
    return {str(o.get("policy", job["policy"])) for o in sweep_jobs(job)}


@pytest.mark.parametrize("name", EVALUATION)
def test_evaluation_sweeps_name_known_methods_and_existing_splits(name):
    job = composed("tokf-evaluate", name)
    sweeper = job["hydra"]["sweeper"]
    grid, lists = sweeper["grid_params"], sweeper.get("list_params") or {}
    assert policies_of(job) <= set(METHODS)
    data = yaml.safe_load((REPO / "conf" / "data" / f"{job['eval_data']}.yaml").read_text())
    assert set(grid["split"].split(",")) <= set(data["splits"])
    assert "${policy}" in job["out_dir"] and "${split}" in job["out_dir"]
    executions = str(grid.get("execution", "")).split(",") if "execution" in grid else []
    executions += lists.get("execution", [])
    if executions:  # one folder per execution too
        assert "${hydra:runtime.choices.execution}" in job["out_dir"]
        assert set(executions) <= {p.stem for p in (REPO / "conf" / "execution").glob("*.yaml")}
    folders = [(o.get("split"), *job_execution(job, o)) for o in sweep_jobs(job)]
    assert len(folders) == len(set(folders)), f"{name}: two jobs write one folder"


# Sweeps (or pairs of sweeps run together) whose tables must carry each learned planner's
# counterparts: the same execution without learning, and (unless only choosing) the network alone.
COUNTERPARTS = [
    (("fig5_6", "no_learning"), True),
    (("levers",), True),
    (("scale",), True),
    (("dense",), True),
    (("pogema_no_learning",), True),
    (("execution_select",), False),
    (("pogema_select",), False),
]


@pytest.mark.parametrize(("names", "alone"), COUNTERPARTS)
def test_every_learned_planner_runs_beside_its_counterparts(names, alone):
    runs = set()
    for name in names:
        job = composed("tokf-evaluate", name)
        runs |= {job_execution(job, overrides) for overrides in sweep_jobs(job)}
    paper = Execution().label()
    without_learning = {label for policy, label in runs if policy in ("pibt", "no_learning")}
    for policy, label in runs:
        if label is None or policy in ("pibt", "no_learning"):
            continue
        assert label in without_learning, f"{names}: {policy} under {label}, no pibt beside it"
        if alone:
            assert (policy, paper) in runs, f"{names}: {policy}, no network alone beside it"


def test_the_counterparts_run_on_the_figure_sweeps_cases():
    figures, counterparts = (composed("tokf-evaluate", n) for n in ("fig5_6", "no_learning"))
    for key in ("eval_data", "instances", "threads"):
        assert figures[key] == counterparts[key]
    splits = (j["hydra"]["sweeper"]["grid_params"]["split"] for j in (figures, counterparts))
    assert len(set(splits)) == 1


def test_pogema_counterparts_run_on_the_test_episodes_inside_pogema():
    job = composed("tokf-evaluate", "pogema_no_learning")
    assert set(job["hydra"]["sweeper"]["grid_params"]["suite"].split(",")) == {
        "pogema_random",
        "pogema_mazes",
    }
    assert job["suite"]["simulator"] == "pogema" and job["suite"]["seeds"] == [0]
    assert job["out_dir"].startswith("outputs/eval/${suite.name}/")  # the POGEMA tables' folder
    assert "${hydra:runtime.choices.execution}" in job["out_dir"]


def test_the_demo_set_covers_the_figure_splits():
    demo = yaml.safe_load(Path(REPO / "conf" / "data" / "demo.yaml").read_text())
    agents = yaml.safe_load((REPO / "conf" / "data" / "gen_agents.yaml").read_text())
    assert set(demo["splits"]) == set(agents["splits"])


def test_no_sweep_is_shadowed_by_a_command_config():
    # conf/ comes first on the search path: a conf/<name>.yaml would silently replace the sweep
    assert not {p.stem for p in SWEEPS.glob("*.yaml")} & {
        p.stem for p in (REPO / "conf").glob("*.yaml")
    }


VARIANTS = {  # a communication study's variant: its runs' suffix, the training's overrides
    "_intent": "model.intent_round=true",
    "_fov15": "world.obs_radius=7 model.fov=15",
}


@pytest.mark.parametrize(
    ("study", "suffix"),
    [(study, suffix) for suffix in VARIANTS for study in ("comm_dense", "comm_mazes")],
)
def test_a_communication_study_s_variant_is_its_header_s_commands(study, suffix):
    # The same families trained with the variant's overrides, runs named <graph><suffix>, which
    # the evaluation's header line reads and the report tells apart (tokf.report.communication).
    import re

    from tokf.report import communication

    overrides = VARIANTS[suffix]
    header = (SWEEPS / f"{study}.yaml").read_text()
    command = header.split(f"--config-name {study} {overrides}", 1)[1]
    line = " ".join(part.strip(" #\\") for part in command.split("\n")[:3])
    run_name = re.search(r"'run_name=(\S+)'", line).group(1)
    assert f"{suffix}-k" in run_name
    lists = re.search(r"'hydra\.sweeper\.list_params=\{(\S+)\}'", line).group(1)
    result = run(
        "tokf-train", "--config-dir", str(SWEEPS), "--config-name", study,
        *overrides.split(), f"run_name={run_name}", "--cfg", "job",
    )
    assert result.returncode == 0, result.stderr[-2000:]
    models = re.search(r"model:\[([^]]+)\]", lists).group(1).split(",")
    hops = re.search(r"model\.hops:\[([^]]+)\]", lists).group(1).split(",")
    seeds = re.search(r"seed:\[([^]]+)\]", lists).group(1).split(",")
    trained = set()
    for model, k, seed in zip(models, hops, seeds, strict=True):
        graph = yaml.safe_load((REPO / "conf" / "model" / f"{model}.yaml").read_text())["graph"]
        name = run_name.replace("${model.graph}", graph).replace("${model.hops}", k)
        trained.add(name.replace("${seed}", seed))
    evaluation = (SWEEPS / f"{study}_eval.yaml").read_text()
    lists = re.findall(r"graph:\[([^]]+)\],hops:\[([^]]+)\]", evaluation)
    graphs, eval_hops = next(
        (g.split(","), k.split(",")) for g, k in lists if g.split(",")[0].endswith(suffix)
    )
    evaluated = {
        f"{study}-{graph}-k{k}-seed{seed}"
        for graph, k in zip(graphs, eval_hops, strict=True)
        for seed in sorted(set(seeds))
    }
    assert evaluated == trained and len(trained) == len(models)
    words = communication.VARIANTS[suffix][0]
    for name in trained:
        parsed = communication.RUN.match(f"{name}-preset")
        assert communication.FAMILIES[parsed["graph"]].endswith(words)
