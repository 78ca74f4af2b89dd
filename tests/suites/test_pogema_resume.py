"""A lifelong suite's run in parts: batches written as they end, shards, a stopped run resumed,
and what must not be resumed (another policy, another suite's maps, a one-shot suite)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from support import run
from test_pogema_lmapf import shipped

from tokf.rollout.pibt import PibtPolicy
from tokf.suites import evaluate_suite, pogema
from tokf.suites.pogema import PogemaSuite
from tokf.suites.pogema.lifelong import pogema_obstacles, resume_sources


@pytest.fixture(scope="module")
def episodes_file(tmp_path_factory):
    """One episodes cache for the module: POGEMA makes the episodes once."""
    pogema.pogema_python()
    return str(tmp_path_factory.mktemp("episodes") / "lmapf.episodes.jsonl")


def suite_config(episodes_file: str, **options) -> dict:
    """The random LMAPF suite cut short (3 maps, 8 and 16 robots, 24 steps) in tokf's world."""
    config = shipped("random")
    config["grid_config"] = {**config["grid_config"], "max_episode_steps": 24}
    config.update(
        max_maps=3, num_agents=[8, 16], simulator="tokf", episodes_file=episodes_file, **options
    )
    return config


def rows(directory) -> dict[str, dict]:
    """``results.csv`` by case, without the timing."""
    table = csv.DictReader((directory / "results.csv").open())
    return {row["case_id"]: {k: v for k, v in row.items() if k != "runtime_s"} for row in table}


class Stopped(Exception):
    """A run stopped from outside (a killed job, a session's end)."""


class StopsAfter(PibtPolicy):
    """PIBT that stops the run once it has begun ``batches`` batches."""

    def __init__(self, batches: int) -> None:
        super().__init__()
        self.batches = batches

    def reset(self, obstacles, goals) -> None:
        if self.batches == 0:
            raise Stopped
        self.batches -= 1
        super().reset(obstacles, goals)


def test_shards_split_the_episodes_and_merge_into_the_whole_run(episodes_file, tmp_path) -> None:
    episodes = PogemaSuite.from_config(suite_config(episodes_file)).episodes()
    shards = [
        PogemaSuite.from_config(suite_config(episodes_file, shard=f"{i}/2")).episodes()
        for i in range(2)
    ]
    names = sorted(e["map_name"] + str(e["num_agents"]) for e in episodes)
    assert sorted(e["map_name"] + str(e["num_agents"]) for s in shards for e in s) == names
    assert [len({e["num_agents"] for e in shard}) for shard in shards] == [2, 2]
    for i in range(2):
        config = suite_config(episodes_file, shard=f"{i}/2")
        evaluate_suite("pibt", PibtPolicy(), config, tmp_path / f"shard{i}", progress=False)
    merged = evaluate_suite(
        "pibt",
        PibtPolicy(),
        suite_config(episodes_file),
        tmp_path / "merged",
        progress=False,
        resume=[tmp_path / "shard0", tmp_path / "shard1"],
    )
    # The shards' episodes, each as its shard ran it (the shield's tie-breaks are drawn per
    # batch, so a shard's episodes need not move as they would in the whole run's batches).
    assert rows(tmp_path / "merged") == {**rows(tmp_path / "shard0"), **rows(tmp_path / "shard1")}
    assert merged["cases"] == 6 and merged["complete"]
    shard = json.loads((tmp_path / "shard0" / "summary.json").read_text())
    assert shard["cases"] == 3 and shard["shard"] == "0/2" and shard["complete"]
    with pytest.raises(ValueError, match="repeats episodes"):
        evaluate_suite(
            "pibt",
            PibtPolicy(),
            suite_config(episodes_file),
            tmp_path / "twice",
            progress=False,
            resume=[tmp_path / "shard0", tmp_path / "shard0"],
        )


def test_a_stopped_run_keeps_its_batches_and_resumes(episodes_file, tmp_path) -> None:
    config = suite_config(episodes_file, batch=2)  # teams of 3 episodes: batches of 2 and 1
    assert [len(b) for b in PogemaSuite.from_config(config).batches(
        PogemaSuite.from_config(config).episodes()
    )] == [2, 1, 2, 1]
    out = tmp_path / "run"
    with pytest.raises(Stopped):
        evaluate_suite("pibt", StopsAfter(3), config, out, progress=False)
    partial = json.loads((out / "summary.json").read_text())
    assert partial["cases"] == 5 and partial["episodes"] == 6 and not partial["complete"]
    assert "so far 5 of 6 episodes" in (out / "suite.md").read_text()
    resumed = evaluate_suite("pibt", StopsAfter(1), config, out, progress=False, resume=[out])
    assert resumed["complete"] and resumed["cases"] == 6
    evaluate_suite("pibt", PibtPolicy(), config, tmp_path / "fresh", progress=False)
    assert rows(out) == rows(tmp_path / "fresh")


def test_resume_refuses_another_run(episodes_file, tmp_path) -> None:
    out = tmp_path / "run"
    evaluate_suite("pibt", PibtPolicy(), suite_config(episodes_file), out, progress=False)
    with pytest.raises(ValueError, match="has policy 'pibt', this run 'other'"):
        evaluate_suite(
            "other", PibtPolicy(), suite_config(episodes_file), tmp_path / "x", resume=[out]
        )
    longer = suite_config(episodes_file)
    longer["grid_config"]["max_episode_steps"] = 32
    with pytest.raises(ValueError, match="max_steps 24, this run 32"):
        evaluate_suite("pibt", PibtPolicy(), longer, tmp_path / "y", resume=[out])
    with pytest.raises(FileNotFoundError, match="has no evaluation"):
        evaluate_suite(
            "pibt", PibtPolicy(), suite_config(episodes_file), tmp_path / "z", resume=[tmp_path]
        )
    one_shot = {**shipped("random"), "name": "pogema_random"}
    one_shot["grid_config"] = {"on_target": "nothing", "collision_system": "soft"}
    with pytest.raises(ValueError, match="lifelong episodes only"):
        evaluate_suite("pibt", PibtPolicy(), one_shot, tmp_path / "w", resume=[out])
    with pytest.raises(ValueError, match="shard must be 'i/n'"):
        PogemaSuite.from_config(suite_config(episodes_file, shard="2/2"))
    # A refused resume into the same folder leaves what was written there as it was.
    written = {f.name: f.read_bytes() for f in out.iterdir()}
    with pytest.raises(ValueError, match="has policy"):
        evaluate_suite("other", PibtPolicy(), suite_config(episodes_file), out, resume=[out])
    assert {f.name: f.read_bytes() for f in out.iterdir()} == written
    # An episode whose recorded map is not the suite's (another maps file under the same names).
    lines = (out / "rollouts.jsonl").read_text().splitlines()
    record = json.loads(lines[0])
    record["map_rows"][0] = "@" * len(record["map_rows"][0])
    (out / "rollouts.jsonl").write_text("\n".join([json.dumps(record), *lines[1:]]) + "\n")
    with pytest.raises(ValueError, match="map is not the suite's map"):
        evaluate_suite(
            "pibt", PibtPolicy(), suite_config(episodes_file), tmp_path / "v", resume=[out]
        )


def test_resume_sources(tmp_path) -> None:
    assert resume_sources(False, tmp_path) == [] and resume_sources(None, tmp_path) == []
    assert resume_sources("auto", tmp_path) == []  # nothing written yet: a fresh run
    assert resume_sources(True, tmp_path) == [tmp_path]
    (tmp_path / "summary.json").write_text("{}")
    assert resume_sources("auto", tmp_path) == [tmp_path]
    assert resume_sources(["a", "b"], tmp_path) == [Path("a"), Path("b")]
    with pytest.raises(ValueError, match="resume must be"):
        resume_sources("sometimes", tmp_path)


def test_tokf_evaluate_resumes_from_the_command_line(episodes_file, tmp_path) -> None:
    common = [
        "suite=pogema_lmapf_random",
        "policy=pibt",
        "suite.max_maps=1",
        "suite.num_agents=[8]",
        "suite.grid_config.max_episode_steps=16",
        "suite.simulator=tokf",
        f"suite.episodes_file={episodes_file}",
        f"out_dir={tmp_path}",
        "progress=false",
    ]
    assert run("tokf-evaluate", *common, "resume=auto").returncode == 0
    again = run("tokf-evaluate", *common, "resume=true")
    assert again.returncode == 0, again.stderr
    assert "1 of 1 episodes read back" in again.stderr
    refused = run("tokf-evaluate", *common, "policy=orca", "resume=true")
    assert refused.returncode != 0 and "has policy 'pibt', this run 'orca'" in refused.stderr


def test_batches_cut_each_team_size_and_keep_the_order() -> None:
    episodes = [{"num_agents": n, "map_name": f"m{i}"} for n in (8, 16) for i in range(5)]
    whole = PogemaSuite(name="s", maps_file="x").batches(episodes)
    assert [[e["map_name"] for e in b] for b in whole] == [[f"m{i}" for i in range(5)]] * 2
    cut = PogemaSuite(name="s", maps_file="x", batch=2).batches(episodes)
    assert [len(b) for b in cut] == [2, 2, 1, 2, 2, 1]
    assert [e for b in cut for e in b] == episodes
    with pytest.raises(ValueError, match="batch must be a positive count"):
        PogemaSuite(name="s", maps_file="x", batch=0)


def test_pogema_map_strings_block_only_their_walls() -> None:
    # POGEMA's warehouse marks start cells '@' and target cells '$': both free (tokf's own map
    # files read '@' as blocked, MovingAI's convention).
    assert pogema_obstacles(".$@\n#.!").tolist() == [[False, False, False], [True, False, False]]
