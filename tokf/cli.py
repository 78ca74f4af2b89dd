"""Hydra entry points: each composes its config and calls one library function.

Errors that come from the user's input (a bad map, an unsolvable instance, a config that does
not fit) are logged as one clear line and exit with status 2, not a traceback.
"""

from __future__ import annotations

import functools
import json
import logging
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

log = logging.getLogger("tokf")
CONFIG_PATH = str(Path(__file__).resolve().parent.parent / "conf")


def _user_errors(function):
    """Turn the library's input errors into one logged line and exit status 2."""

    @functools.wraps(function)
    def wrapper(cfg: DictConfig):
        from tokf.data.generate import DatasetMismatchError
        from tokf.data.spec import DatasetSpecError
        from tokf.expert import SolverError
        from tokf.suites.pogema import PogemaError
        from tokf.world import InvalidInstanceError, MapFormatError

        try:
            return function(cfg)
        except (
            FileNotFoundError,
            MapFormatError,
            InvalidInstanceError,
            SolverError,
            DatasetSpecError,
            DatasetMismatchError,
            PogemaError,
            ValueError,
        ) as error:
            log.error("%s: %s", type(error).__name__, error)
            sys.exit(2)

    return wrapper


def _set_threads(threads: int | None) -> None:
    """Pin torch's intra-op threads (``threads=``); null leaves torch's default."""
    if threads:
        import torch

        torch.set_num_threads(int(threads))


@hydra.main(config_path=CONFIG_PATH, config_name="generate", version_base="1.3")
@_user_errors
def generate(cfg: DictConfig) -> None:
    """``tokf-generate``: a dataset of random instances and expert solutions."""
    from tokf.data.export import export_movingai
    from tokf.data.generate import generate_dataset
    from tokf.data.spec import DatasetSpec

    spec = DatasetSpec.from_dict(OmegaConf.to_container(cfg.data, resolve=True), seed=cfg.seed)
    shards = None if cfg.shard is None else [int(cfg.shard)]
    manifest = generate_dataset(spec, cfg.out_dir, cfg.num_workers, shards, cfg.progress)
    stats = manifest["solver_stats"]
    log.info(
        "%s: %d cases in %d shards; %d draws replaced after the budget, %d by fallback; "
        "solver runtime p50 %.4f s, p99 %.4f s",
        cfg.out_dir,
        stats["cases"],
        len(manifest["shards"]),
        stats["replaced_after_budget"],
        stats["solved_by_fallback"],
        stats["runtime_s"]["p50"],
        stats["runtime_s"]["p99"],
    )
    if cfg.export == "movingai":
        if not manifest["complete"]:
            log.warning("export skipped: shards %s are still missing", manifest["missing_shards"])
        else:
            log.info("exported MovingAI files to %s", export_movingai(cfg.out_dir))
    elif cfg.export is not None:
        raise ValueError(f"export must be null or movingai, got {cfg.export!r}")


@hydra.main(config_path=CONFIG_PATH, config_name="solve", version_base="1.3")
@_user_errors
def solve(cfg: DictConfig) -> None:
    """``tokf-solve``: one MovingAI instance with the expert, written as JSON."""
    from tokf.expert import solve as solve_instance
    from tokf.io import atomic_write_text
    from tokf.world import check_paths, read_scen

    instance = read_scen(cfg.scen_file, int(cfg.num_agents), cfg.map_file)
    solution = solve_instance(
        instance, solver=cfg.solver, time_limit=float(cfg.time_limit), weight=float(cfg.weight)
    )
    problems = check_paths(instance.grid.obstacles, instance.starts, instance.goals, solution.paths)
    if problems:  # the expert's own bug, never the user's: fail loudly
        raise RuntimeError(f"expert returned an invalid plan: {problems[:3]}")
    out = Path(cfg.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(solution.to_json_dict()) + "\n")
    log.info(
        "%s with %d agents: %s sum of costs %d, makespan %d, %.3f s -> %s",
        Path(cfg.scen_file).name,
        instance.num_agents,
        solution.solver,
        solution.sum_of_costs,
        solution.makespan,
        solution.runtime_s,
        out,
    )


@hydra.main(config_path=CONFIG_PATH, config_name="train", version_base="1.3")
@_user_errors
def train(cfg: DictConfig) -> None:
    """``tokf-train``: imitation learning of one policy (Lightning, configs by concern)."""
    from hydra.utils import instantiate
    from lightning.pytorch import seed_everything

    from tokf.training.fit import cpu_precision, finished, fit, resume_path, warm_start

    if cfg.model.fov != 2 * cfg.world.obs_radius + 1:
        raise ValueError(
            f"model.fov={cfg.model.fov} does not match world.obs_radius="
            f"{cfg.world.obs_radius} (fov = 2 * obs_radius + 1)"
        )
    if cfg.resume == "auto" and finished(cfg.out_dir, cfg.trainer.max_epochs):
        # a rerun sweep leaves finished runs (their logs, times and policy) as they are
        log.info(
            "%s: already trained %d epochs; nothing to do", cfg.out_dir, cfg.trainer.max_epochs
        )
        return
    _set_threads(cfg.threads)
    # Lightning installs console handlers of its own; Hydra's root handler prints once.
    for name in ("lightning", "lightning.pytorch", "lightning.fabric"):
        logging.getLogger(name).handlers.clear()
        logging.getLogger(name).propagate = True
    seed_everything(cfg.seed, workers=True)
    ckpt_path = resume_path(cfg.out_dir, cfg.resume)
    callbacks = {name: c for name, c in cfg.callbacks.items() if c is not None}
    if not cfg.online_expert:
        callbacks.pop("online_expert", None)
    loggers = [instantiate(logger) for logger in cfg.logger.values() if logger is not None]
    trainer_cfg = cfg.trainer
    if trainer_cfg.get("precision") == "auto" and trainer_cfg.get("accelerator") == "cpu":
        trainer_cfg = OmegaConf.merge(trainer_cfg, {"precision": cpu_precision()})
        log.info("trainer.precision=auto: %s on this CPU", trainer_cfg.precision)
    trainer = instantiate(
        trainer_cfg,
        logger=loggers,
        callbacks=[instantiate(c) for c in callbacks.values()],
    )
    module = instantiate(cfg.module)
    if cfg.init_from is not None and ckpt_path is None:  # a resumed run has its own weights
        warm_start(module, cfg.init_from)
    fit(trainer, module, instantiate(cfg.datamodule), cfg.out_dir, ckpt_path)


@hydra.main(config_path=CONFIG_PATH, config_name="evaluate", version_base="1.3")
@_user_errors
def evaluate(cfg: DictConfig) -> None:
    """``tokf-evaluate``: roll a policy out on a split, on .scen files or on a suite; with
    ``tracking=wandb`` the finished evaluation is logged to W&B."""
    tracking = None
    if cfg.get("tracking"):
        from tokf.tracking import TrackingConfig

        tracking = TrackingConfig.from_dict(OmegaConf.to_container(cfg.tracking, resolve=True))
    _evaluate(cfg)
    if tracking is not None:
        from tokf.tracking import log_evaluation

        logged = {
            key: OmegaConf.to_container(cfg[key], resolve=True)
            if isinstance(cfg[key], DictConfig)
            else cfg[key]
            for key in ("policy", "instances", "num_agents", "mode", "protocol", "execution")
        }
        logged["suite"] = (cfg.get("suite") or {}).get("name")
        log_evaluation(tracking, cfg.out_dir, logged)


def _evaluate(cfg: DictConfig) -> None:
    """The evaluation itself (:func:`evaluate`)."""
    from tokf.rollout.evaluate import evaluate_policy, open_policy
    from tokf.world.turning import check_action_model

    _set_threads(cfg.threads)
    execution = OmegaConf.to_container(cfg.execution, resolve=True)
    planner = OmegaConf.to_container(cfg.rhcr, resolve=True)
    action_model = cfg.world.action_model
    if action_model is not None:
        check_action_model(action_model)
    if cfg.get("suite"):
        from tokf.suites import evaluate_suite
        from tokf.suites.pogema.lifelong import resume_sources

        if cfg.instances:
            raise ValueError("give instances= or suite=, not both")
        suite = OmegaConf.to_container(cfg.suite, resolve=True)
        for key in ("scen", "map"):  # suite=movingai scen=... map=...
            if cfg.get(key):
                suite[key] = cfg[key]
        if action_model:
            if suite.get("kind") != "lorr" and action_model != "four_connected":
                raise ValueError(
                    f"world.action_model={action_model}: turning robots run in suite=lorr2023"
                )
            if suite.get("kind") == "lorr":
                suite["action_model"] = action_model
        name, loaded = open_policy(
            cfg.policy, execution, cfg.seed, cfg.device, cfg.sampling, cfg.zoo, planner
        )
        summary = evaluate_suite(
            name,
            loaded,
            suite,
            cfg.out_dir,
            resume=resume_sources(cfg.resume, cfg.out_dir),
            seed=cfg.seed,
            progress=cfg.progress,
            batch_size=cfg.batch_size,
            device=cfg.device,
            venv=cfg.pogema_venv,
        )
        # a lifelong suite has no success: its measure is throughput
        measure = "success rate" if "success_rate" in summary else "throughput"
        log.info(
            "%s on suite %s: %s %.3f over %d cases -> %s",
            cfg.policy,
            suite.get("name"),
            measure,
            summary.get("success_rate", summary.get("throughput")),
            summary["cases"],
            cfg.out_dir,
        )
        return
    if action_model not in (None, "four_connected"):
        raise ValueError(f"world.action_model={action_model}: turning robots run in suite=lorr2023")
    if cfg.resume:
        raise ValueError(
            "resume reads back the episodes of lifelong suites (suite=pogema_lmapf_*, lorr2023)"
        )
    if cfg.mode == "lifelong":
        from tokf.rollout.lifelong import evaluate_lifelong

        summary = evaluate_lifelong(
            cfg.policy,
            cfg.instances,
            cfg.out_dir,
            cfg.max_steps,
            cfg.tasks.seed,
            cfg.num_agents,
            batch_size=cfg.batch_size,
            seed=cfg.seed,
            device=cfg.device,
            progress=cfg.progress,
            eval_sampling=cfg.sampling,
            zoo_dir=cfg.zoo,
            execution=execution,
            planner=planner,
        )
        log.info(
            "%s on %s (lifelong, %d steps): throughput %.3f over %d cases -> %s",
            cfg.policy,
            cfg.instances,
            cfg.max_steps,
            summary["throughput"],
            summary["cases"],
            cfg.out_dir,
        )
        return
    if cfg.mode != "oneshot":
        raise ValueError(f"mode must be oneshot or lifelong, got {cfg.mode!r}")
    summary = evaluate_policy(
        cfg.policy,
        cfg.instances,
        cfg.out_dir,
        cfg.num_agents,
        batch_size=cfg.batch_size,
        seed=cfg.seed,
        device=cfg.device,
        expert_solver=cfg.expert.solver,
        expert_time_limit=cfg.expert.time_limit,
        expert_fallback=cfg.expert.get("fallback"),
        progress=cfg.progress,
        eval_sampling=cfg.sampling,
        zoo_dir=cfg.zoo,
        execution=execution,
        protocol=cfg.protocol,
        planner=planner,
    )
    flowtime = summary["flowtime_increase"]
    log.info(
        "%s on %s: success rate %.3f, flowtime increase %s over %d cases -> %s",
        cfg.policy,
        cfg.instances,
        summary["success_rate"],
        "n/a" if flowtime is None else f"{flowtime:.4f}",
        summary["cases"],
        cfg.out_dir,
    )


@hydra.main(config_path=CONFIG_PATH, config_name="report", version_base="1.3")
@_user_errors
def report(cfg: DictConfig) -> None:
    """``tokf-report``: the paper's figures and tables from finished evaluations and runs."""
    from tokf.report.report import build_report
    from tokf.training.zoo import machine_description

    readme = build_report(
        cfg.eval_dir,
        cfg.runs_dir,
        cfg.zoo_dir,
        cfg.out_dir,
        agents_data=cfg.agents_data,
        size_data=cfg.size_data,
        experiment=cfg.experiment_name,
        machine=machine_description(),
        li_data=cfg.li_data,
        scale_data=cfg.scale_data,
        dense_data=cfg.dense_data,
        seeds_csv=cfg.seeds_csv,
        comm_dir=cfg.comm_dir,
        headline_csv=cfg.headline_csv,
        headline_suites_csv=cfg.headline_suites_csv,
        docs_dir=cfg.docs_dir,
        readme=cfg.readme,
        lorr_csv=cfg.lorr_csv,
        paper_csv=cfg.paper_csv,
        wandb_dir=cfg.wandb_dir,
        dense_csv=cfg.dense_csv,
    )
    log.info("report written: %s", readme)


@hydra.main(config_path=CONFIG_PATH, config_name="animate", version_base="1.3")
@_user_errors
def animate(cfg: DictConfig) -> None:
    """``tokf-animate``: one evaluated case as an animated GIF."""
    from tokf.report.animate import animate_from_eval

    path = animate_from_eval(
        cfg.eval_dir,
        cfg.out_file,
        case=cfg.case,
        comm_radius=float(cfg.comm_radius),
        focus_agent=cfg.focus_agent,
        fps=int(cfg.fps),
    )
    log.info("animation written: %s", path)


@hydra.main(config_path=CONFIG_PATH, config_name="view", version_base="1.3")
@_user_errors
def _view(cfg: DictConfig) -> None:
    from tokf.report.view import view_run

    path = view_run(
        cfg.run_dir,
        cfg.out_file,
        case=cfg.case,
        comm_radius=None if cfg.comm_radius is None else float(cfg.comm_radius),
        stuck_steps=int(cfg.stuck_steps),
    )
    log.info("viewer page written: %s (open it in a browser)", path)


def view() -> None:
    """``tokf-view RUN_DIR [case=...]``: one run's replay as a self-contained HTML page.

    A first argument that is neither an option nor ``key=value`` is the run folder
    (``run_dir=RUN_DIR`` works too); quoted for Hydra where it has to be."""
    import re

    if len(sys.argv) > 1 and not sys.argv[1].startswith("-") and "=" not in sys.argv[1]:
        folder = sys.argv[1]
        plain = re.fullmatch(r"[\w./:~+-]+", folder) or "'" in folder
        sys.argv[1] = f"run_dir={folder}" if plain else f"run_dir='{folder}'"
    _view()


@hydra.main(config_path=CONFIG_PATH, config_name="zoo_export", version_base="1.3")
@_user_errors
def zoo(cfg: DictConfig) -> None:
    """``tokf-zoo``: finished training runs -> named models with their cards."""
    from tokf.training.zoo import export_zoo

    _set_threads(cfg.threads)
    names = None if cfg.names is None else list(cfg.names)
    written = export_zoo(
        cfg.jobs,
        cfg.out_dir,
        cfg.test_instances,
        cfg.eval_dir,
        names,
        progress=cfg.progress,
        experiment=cfg.experiment_name,
        name_suffix=cfg.get("name_suffix") or "",
        execution=OmegaConf.to_container(cfg.execution, resolve=True),
        checkpoint=cfg.checkpoint,
    )
    log.info("%d models written to %s", len(written), cfg.out_dir)


@hydra.main(config_path=CONFIG_PATH, config_name="export", version_base="1.3")
@_user_errors
def export(cfg: DictConfig) -> None:
    """``tokf-export``: a policy as a TorchScript or ONNX file of one robot's decision."""
    from tokf.deploy import export_policy

    card = export_policy(cfg.policy, cfg.format, cfg.out_dir, seed=cfg.seed)
    print(json.dumps(card["check"]))
