"""POGEMA's lifelong track (LMAPF): trusted by its own checks against POGEMA 1.4.0, run for real
on a few maps, team sizes and short episodes."""

from __future__ import annotations

import csv
import json
from types import SimpleNamespace

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from support import REPO, run

from tokf.rollout.pibt import PibtPolicy
from tokf.suites import evaluate_suite, pogema
from tokf.suites.pogema import (
    PogemaError,
    PogemaProcess,
    PogemaSuite,
    lifelong_metrics,
    lifelong_metrics_match,
    marked_tasks,
    published_rows,
    run_lifelong_suite,
    run_lifelong_team,
    run_suite,
)
from tokf.suites.pogema.lifelong import _target_problem
from tokf.world import IDLE

TRACK = {"on_target": "restart", "collision_system": "soft", "observation_type": "POMAPF"}


def shipped(name: str) -> dict:
    """``conf/suite/pogema_lmapf_<name>.yaml`` as ``tokf-evaluate`` resolves it."""
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=[f"suite=pogema_lmapf_{name}", "policy=x", "out_dir=x"])
    return OmegaConf.to_container(cfg.suite, resolve=True)


def lmapf_suite(
    name: str = "random", maps: int = 2, agents=(8,), steps: int = 32, **options
) -> PogemaSuite:
    """A shipped lifelong suite cut short: its first ``maps`` maps, ``agents``, ``steps``."""
    config = shipped(name)
    config["grid_config"] = {**config["grid_config"], "max_episode_steps": steps}
    config.update(max_maps=maps, num_agents=list(agents), **options)
    return PogemaSuite.from_config(config)


@pytest.fixture(scope="module")
def pogema_python():
    """POGEMA's own environment (created on first use, as a user's first run does)."""
    return pogema.pogema_python()


class Cycle:
    """Every robot takes up, left, down, right, idle in turn: each action reaches POGEMA."""

    def reset(self, obstacles, goals) -> None:
        self.t = 0

    def act(self, positions, goals=None):
        self.t += 1
        return np.full(positions.shape[:2], (self.t - 1) % 5)


class Idle:
    def reset(self, obstacles, goals) -> None:
        pass

    def act(self, positions, goals=None):
        return np.full(positions.shape[:2], IDLE)


def test_shipped_suites_have_the_tracks_settings() -> None:
    expected = {
        "random": (256, [8, 16, 24, 32, 48, 64], [0], 128),
        "mazes": (128, [8, 16, 24, 32, 48, 64], [0], 128),
        "warehouse": (256, [32, 64, 96, 128, 160, 192], list(range(128)), 1),
    }
    for name, (steps, agents, seeds, maps) in expected.items():
        suite = PogemaSuite.from_config(shipped(name))
        assert suite.lifelong and suite.tasks == "seeded" and suite.simulator == "pogema"
        assert suite.grid_config == {**TRACK, "max_episode_steps": steps}
        assert suite.num_agents == agents and suite.seeds == seeds and len(suite.maps()) == maps
        assert suite.published == ["RHCR", "Follower", "MATS-LP", "ASwitcher", "LSwitcher", "MAMBA"]
        # The settings the published rows were measured with, as the benchmark's files say.
        assert suite.published_settings() == suite.grid_config
        episode = suite.episodes()[0]["grid_config"]
        assert {k: episode[k] for k in suite.grid_config} == suite.grid_config
        assert "agents_xy" not in episode and episode["seed"] == seeds[0]


def test_recomputed_throughput_counts_arrivals_after_each_move() -> None:
    # Robot 0 reaches (0, 1) at t=1, gets (0, 2), reaches it at t=2; robot 1 never arrives.
    paths = np.array([[[0, 0], [3, 3]], [[0, 1], [3, 3]], [[0, 2], [3, 3]], [[0, 2], [3, 3]]])
    held = np.array([[[0, 1], [1, 1]], [[0, 2], [1, 1]], [[2, 2], [1, 1]]])
    ours = lifelong_metrics(paths, held, max_episode_steps=3)
    assert ours["throughput"] == 2 / 3 and ours["goals_reached"].tolist() == [2, 0]
    assert lifelong_metrics_match(ours, {"avg_throughput": 2 / 3})
    assert not lifelong_metrics_match(ours, {"avg_throughput": 1.0})
    assert not lifelong_metrics_match(ours, {"CSR": 1.0})  # POGEMA reported no throughput


def test_settings_reach_pogema(pogema_python) -> None:
    results = run_lifelong_suite(PibtPolicy(), lmapf_suite(steps=40), progress=False)
    for result in results:
        assert len(result.paths) == 41  # POGEMA ended the episode at max_episode_steps
        # on_target restart: POGEMA's lifelong metric, and targets that move on arrival
        assert set(result.reported) == {"avg_throughput"}
        assert (result.targets[1:] != result.targets[:-1]).any()
    with PogemaProcess(pogema_python) as process:
        bogus = lmapf_suite(grid_config={**TRACK, "observation_type": "bogus"})
        with pytest.raises(PogemaError, match="observation_type"):
            process.request({"op": "reset", "episodes": bogus.episodes()})


def test_every_action_reaches_pogema_as_sent(pogema_python) -> None:
    with PogemaProcess(pogema_python) as process:
        results = run_lifelong_team(Cycle(), process, lmapf_suite().episodes())
    assert [len(r.paths) for r in results] == [33, 33]
    assert all((np.diff(r.paths, axis=0) != 0).any() for r in results)  # they did move


def test_a_wrong_action_order_is_caught(pogema_python, monkeypatch) -> None:
    monkeypatch.setattr("tokf.suites.pogema.lifelong.TO_POGEMA", np.arange(5))  # tokf's order
    with pytest.raises(PogemaError, match="did not move the agents as sent"):
        run_lifelong_suite(Cycle(), lmapf_suite(maps=1), progress=False)


def test_throughput_matches_pogemas_episode_by_episode(pogema_python) -> None:
    suites = [
        lmapf_suite("random", maps=3, agents=(8, 64), steps=128),
        lmapf_suite("mazes", maps=2, agents=(16,), steps=64),
        # The warehouse draws new targets from its '$' and '.' cells (POGEMA's other generator).
        lmapf_suite("warehouse", agents=(96,), steps=64, seeds=[0, 1]),
    ]
    for suite in suites:
        results = run_lifelong_suite(PibtPolicy(), suite, progress=False)
        for result in results:
            assert lifelong_metrics_match(result.ours, result.reported), result.case_id
            assert result.ours["throughput"] > 0
    idle = run_lifelong_suite(Idle(), lmapf_suite(), progress=False)
    assert [r.reported["avg_throughput"] for r in idle] == [0, 0]


def test_a_target_pogema_did_not_announce_is_caught() -> None:
    sequences = [[[[0, 1], [0, 2]], [[1, 1], [2, 2]]]]  # one episode, two robots
    before = np.array([[[0, 1], [1, 1]]])
    reached = np.ones((1, 2), dtype=np.int64)
    arrived = np.array([[True, False]])

    def problem(after, reached=reached):
        return _target_problem(sequences, reached, arrived, before, np.array([after]))

    assert problem([[0, 2], [1, 1]]) is None
    wrong = problem([[5, 5], [1, 1]])
    assert wrong[:2] == (0, 0) and "announced sequence has [0, 2]" in wrong[2]
    moved = problem([[0, 2], [2, 2]])
    assert moved[:2] == (0, 1) and "off its target" in moved[2]
    # Past the announced sequence (its last target reached at the last step): POGEMA's own draw.
    assert problem([[9, 9], [1, 1]], reached=reached + 1) is None


def test_scenario_files_give_the_episodes_the_seed_gives(pogema_python) -> None:
    for name, options in (("random", {}), ("warehouse", {"seeds": [3, 4], "agents": (64,)})):
        seeded = lmapf_suite(name, steps=64, **options)
        scenario = lmapf_suite(name, steps=64, tasks="scenario", **options)
        assert "targets_xy" in scenario.episodes()[0]["grid_config"]
        inside = run_lifelong_suite(PibtPolicy(), seeded, progress=False)
        replayed = run_lifelong_suite(PibtPolicy(), scenario, progress=False)
        for a, b in zip(inside, replayed):
            assert np.array_equal(a.paths, b.paths) and np.array_equal(a.targets, b.targets)
            assert a.reported == b.reported and a.ours["throughput"] == b.ours["throughput"]


def test_marked_tasks_start_on_dollar_cells_and_target_at_cells() -> None:
    rows = shipped("warehouse_marks")
    suite = PogemaSuite.from_config(rows)
    assert suite.name == "pogema_lmapf_warehouse_marks" and suite.tasks == "marks"
    assert suite.grid_config == PogemaSuite.from_config(shipped("warehouse")).grid_config
    grid = next(iter(suite.maps().values())).split()
    starts, targets = marked_tasks("\n".join(grid), seed=3, steps=256)
    assert len(starts) == 192 == len({tuple(s) for s in starts})  # every '$' cell, once
    assert all(grid[r][c] == "$" for r, c in starts)
    for start, sequence in zip(starts, targets):
        assert all(grid[r][c] == "@" for r, c in sequence)
        legs = zip([start, *sequence[:-1]], sequence)
        lengths = [abs(a[0] - b[0]) + abs(a[1] - b[1]) for a, b in legs]
        assert min(lengths) > 0 and sum(lengths) >= 256 > sum(lengths[:-1]) and len(lengths) > 1
    again, other = marked_tasks("\n".join(grid), 3, 256), marked_tasks("\n".join(grid), 4, 256)
    assert again == (starts, targets) and other[0] != starts
    # A team is the first N robots of the seed's draw, whatever N.
    episodes = PogemaSuite.from_config({**rows, "num_agents": [32, 64], "seeds": [3]}).episodes()
    small, large = (e["grid_config"] for e in episodes)
    assert small["agents_xy"] == starts[:32] == large["agents_xy"][:32]
    assert small["targets_xy"] == targets[:32] and len(large["targets_xy"]) == 64
    with pytest.raises(ValueError, match="has 192 start cells .'\\$'., fewer than 193 robots"):
        PogemaSuite.from_config({**rows, "num_agents": [193]}).episodes()
    with pytest.raises(ValueError, match="needs '\\$' start cells .* the map has 0 and 0"):
        marked_tasks("...\n.#.\n...", 0, 64)
    with pytest.raises(ValueError, match="tasks marks gives lifelong target sequences"):
        PogemaSuite.from_config({**rows, "grid_config": {**TRACK, "on_target": "nothing"}})


def test_pogema_runs_the_marked_episodes(pogema_python) -> None:
    suite = lmapf_suite("warehouse_marks", agents=(32,), steps=48, seeds=[0])
    [result] = run_lifelong_suite(PibtPolicy(), suite, progress=False)
    grid = next(iter(suite.maps().values())).split()
    starts, targets = marked_tasks("\n".join(grid), 0, 48)
    assert result.paths[0].tolist() == starts[:32]
    held = {tuple(t) for t in result.targets.reshape(-1, 2).tolist()}
    assert held <= {tuple(t) for sequence in targets[:32] for t in sequence}
    assert result.ours["throughput"] == result.reported["avg_throughput"] > 0


def test_published_rows_are_read_right() -> None:
    suite = PogemaSuite.from_config(shipped("random"))
    maps = [f"validation-random-seed-00{i}" for i in range(3)]
    results = [
        SimpleNamespace(episode={"map_name": m, "num_agents": n, "seed": 0})
        for m in maps
        for n in (8, 64)
    ]
    rows = {(r["method"], r["num_agents"]): r for r in published_rows(suite, results)}
    assert len(rows) == 12 and {r["episodes"] for r in rows.values()} == {3}
    # By hand from 01-random-lmapf-results.csv, its rows of these three maps:
    assert rows[("RHCR", 64)]["throughput"] == pytest.approx(
        (4.98828125 + 5.04296875 + 4.27734375) / 3
    )
    assert rows[("MAMBA", 8)]["throughput"] == pytest.approx(
        (0.46484375 + 1.3046875 + 0.54296875) / 3
    )
    # The warehouse: MATS-LP was published on seeds 0..49 only; the means are over those.
    warehouse = PogemaSuite.from_config(shipped("warehouse"))
    results = [
        SimpleNamespace(episode={"map_name": "wfi_warehouse", "num_agents": 32, "seed": s})
        for s in (0, 1, 127)
    ]
    rows = {r["method"]: r for r in published_rows(warehouse, results)}
    assert rows["RHCR"]["episodes"] == 3 and rows["MATS-LP"]["episodes"] == 2
    assert rows["RHCR"]["throughput"] == pytest.approx((1.1953125 + 1.1796875 + 1.2578125) / 3)
    assert rows["MATS-LP"]["throughput"] == pytest.approx((1.09765625 + 1.08203125) / 2)
    # Other settings than the published rows': not comparable, left out.
    assert published_rows(lmapf_suite(steps=32), results[:1]) == []


def test_bad_settings_name_the_problem(pogema_python) -> None:
    with pytest.raises(ValueError, match=r"tasks must be one of \('seeded', 'scenario', 'marks'\)"):
        lmapf_suite(tasks="scenarios")
    with pytest.raises(ValueError, match="needs grid_config.on_target restart, not 'nothing'"):
        lmapf_suite(tasks="scenario", grid_config={**TRACK, "on_target": "nothing"})
    with pytest.raises(ValueError, match="tasks scenario needs a scenarios_file"):
        lmapf_suite(tasks="scenario", scenarios_file=None)
    with pytest.raises(ValueError, match="collision_system soft and on_target nothing or restart"):
        lmapf_suite(simulator="tokf", grid_config={**TRACK, "collision_system": "priority"})
    with pytest.raises(ValueError, match="no scenario for map validation-random-seed-000 seed 5"):
        lmapf_suite(tasks="scenario", seeds=[5]).episodes()
    with pytest.raises(ValueError, match="has 64 robots, fewer than 65"):
        lmapf_suite(tasks="scenario", agents=(65,)).episodes()
    with pytest.raises(ValueError, match="is lifelong .* run it with"):
        run_suite(PibtPolicy(), lmapf_suite(), progress=False)
    with pytest.raises(ValueError, match="plans one-shot instances only"):
        evaluate_suite("expert", None, shipped("random"), "unused")


def test_tokfs_world_replays_pogemas_lifelong_episodes_move_for_move(
    pogema_python, tmp_path
) -> None:
    options = {"maps": 3, "agents": (8, 64), "steps": 128}
    inside = run_lifelong_suite(PibtPolicy(), lmapf_suite(**options), progress=False)
    episodes_file = tmp_path / "episodes.jsonl"
    replay = lmapf_suite(**options, simulator="tokf", episodes_file=str(episodes_file))
    replayed = run_lifelong_suite(PibtPolicy(), replay, progress=False)
    assert len(episodes_file.read_text().splitlines()) == 6  # POGEMA made each episode once
    for pogema_run, tokf_run in zip(inside, replayed):
        assert np.array_equal(pogema_run.paths, tokf_run.paths), pogema_run.case_id
        # The target given after the last move may lie past POGEMA's announced sequence (its
        # own draw there, the sequence cycled in tokf's world); no move depends on it.
        assert np.array_equal(pogema_run.targets[:-1], tokf_run.targets[:-1])
        assert pogema_run.ours["throughput"] == tokf_run.ours["throughput"]
        assert pogema_run.ours["throughput"] == pogema_run.reported["avg_throughput"]
        assert pogema_run.shielded_moves == tokf_run.shielded_moves and tokf_run.reported == {}

    class NoPogema:
        def __init__(self, *_):
            raise AssertionError("POGEMA was started although every episode was cached")

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr("tokf.suites.pogema.episodes.PogemaProcess", NoPogema)
        again = run_lifelong_suite(PibtPolicy(), replay, progress=False)
    assert [r.ours["throughput"] for r in again] == [r.ours["throughput"] for r in replayed]


def test_evaluate_writes_the_lifelong_files_and_table(pogema_python, tmp_path) -> None:
    config = shipped("random")
    config.update(max_maps=2, num_agents=[8, 16])
    summary = evaluate_suite("pibt", PibtPolicy(), config, tmp_path, progress=False)
    assert summary["mode"] == "lifelong" and summary["metrics_mismatched"] == 0
    assert set(summary["by_num_agents"]) == {"8", "16"} and summary["cases"] == 4
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert len(rows) == 4 and {r["metrics_match"] for r in rows} == {"True"}
    assert all(float(r["throughput"]) == float(r["pogema_avg_throughput"]) for r in rows)
    table = list(csv.DictReader((tmp_path / "suite.csv").open()))
    assert [r["method"] for r in table[:2]] == ["pibt (argmax, pibt)"] * 2
    assert {r["method"] for r in table[2:]} == {
        "RHCR",
        "Follower",
        "MATS-LP",
        "ASwitcher",
        "LSwitcher",
        "MAMBA",
    }
    assert "beside the published rows" in (tmp_path / "suite.md").read_text()
    rollout = json.loads((tmp_path / "rollouts.jsonl").read_text().splitlines()[0])
    assert len(rollout["paths"]) == 8 and len(rollout["paths"][0]) == 257
    assert all(goals[0][0] == 0 for goals in rollout["goals"])  # [t, row, col], first at t=0
    assert sum(rollout["goals_reached"]) == int(rows[0]["goals_reached"])


def test_tokf_evaluate_runs_a_lifelong_suite_in_one_command(pogema_python, tmp_path) -> None:
    done = run(
        "tokf-evaluate",
        "suite=pogema_lmapf_mazes",
        "policy=pibt",
        "suite.max_maps=2",
        "suite.num_agents=[8]",
        "suite.grid_config.max_episode_steps=32",
        f"out_dir={tmp_path}",
        "progress=false",
    )
    assert done.returncode == 0, done.stderr
    assert "throughput" in done.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["suite"] == "pogema_lmapf_mazes" and summary["cases"] == 2
    assert "published rows: other settings" in (tmp_path / "suite.md").read_text()
