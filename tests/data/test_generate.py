"""Dataset generation: determinism across workers, resumability, kill safety, validity."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from support import data_config

from tokf.data.dataset import load_split, read_manifest
from tokf.data.generate import (
    SOLVER_CODES,
    DatasetMismatchError,
    generate_dataset,
    generate_shard,
)
from tokf.data.shards import read_npz, sha256_of, write_npz
from tokf.data.spec import DatasetSpec, DatasetSpecError
from tokf.world import check_paths, joint_move_conflicts


def tiny_spec(**changes) -> DatasetSpec:
    config = data_config("smoke")
    config.update(changes)
    return DatasetSpec.from_dict(config)


def shard_hashes(folder) -> dict[str, str]:
    return {s["file"]: s["sha256"] for s in read_manifest(folder)["shards"]}


def test_write_npz_is_byte_reproducible(tmp_path):
    arrays = {"b": np.arange(5), "a": np.ones((2, 3), dtype=bool)}
    first = write_npz(tmp_path / "one.npz", arrays)
    second = write_npz(tmp_path / "two.npz", dict(reversed(list(arrays.items()))))
    assert first == second == sha256_of(tmp_path / "one.npz")
    loaded = read_npz(tmp_path / "one.npz")
    assert np.array_equal(loaded["b"], arrays["b"]) and loaded["a"].dtype == bool


def test_configs_compose_into_valid_specs():
    names = ("paper", "cpu", "smoke", "gen_agents", "gen_size", "demo", "li_agents", "scale")
    for name in (*names, "mixed", "mazes", "maze_crowds", "maze_crowds_lns"):
        spec = DatasetSpec.from_dict(data_config(name))
        assert spec.name == name
    refined = DatasetSpec.from_dict(data_config("maze_crowds_lns"))
    assert refined.solver.refine_rounds == 200
    assert refined.splits == DatasetSpec.from_dict(data_config("maze_crowds")).splits
    paper = DatasetSpec.from_dict(data_config("paper"))
    assert [(s.name, s.num_maps) for s in paper.splits] == [
        ("train", 420),
        ("valid", 90),
        ("test", 90),
    ]
    assert sum(s.num_cases for s in paper.splits) == 30_000
    assert len(paper.shards()) == 60
    gen = DatasetSpec.from_dict(data_config("gen_agents"))
    assert [s.num_agents for s in gen.splits] == [10, 20, 30, 40, 50, 60]
    demo = DatasetSpec.from_dict(data_config("demo"))
    assert [(s.num_agents, s.num_maps) for s in demo.splits] == [(n, 20) for n in range(10, 70, 10)]
    sizes = DatasetSpec.from_dict(data_config("gen_size"))
    assert [s.height for s in sizes.splits] == [10, 15, 20, 25, 30]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"colour": "red"}, "unknown keys ['colour']"),
        ({"splits": {"train": {"num_map": 3}}}, "split 'train' has unknown keys ['num_map']"),
        ({"splits": {"train": {}}}, "split 'train' has no num_maps"),
        ({"num_agents": 300}, "do not fit"),
        ({"solver": {"name": "astar"}}, "solver.name must be cbs, ecbs, lacam or rhcr"),
        ({"solver": {"name": "rhcr", "window": 3, "horizon": 5}}, "1 <= horizon <= window"),
        ({"map_kind": "cave"}, "map_kind must be one of"),
        ({"solver": {"name": "lacam", "refine_rounds": -1}}, "refine_rounds must be >= 0"),
        ({"map_kind": "maze", "obstacle_density": 0.8}, "below 0.75"),
    ],
)
def test_bad_configs_name_the_problem(change, message):
    with pytest.raises(DatasetSpecError, match=message.replace("[", r"\[").replace("]", r"\]")):
        tiny_spec(**change)


def test_maze_splits_and_the_fingerprint_of_random_ones():
    random = tiny_spec()
    assert random.fingerprint() == tiny_spec(map_kind="random").fingerprint()
    assert "map_kind" not in random.to_dict()["splits"][0]  # datasets made before map_kind
    mazes = tiny_spec(splits={"train": {"num_maps": 1, "map_kind": "maze"}})
    assert mazes.splits[0].map_kind == "maze" and mazes.fingerprint() != random.fingerprint()
    arrays, _ = generate_shard(mazes, mazes.shards()[0])
    assert not arrays["maps"][:, 0::2, 0::2].any() and arrays["maps"].any()
    # LaCAM's swap likewise: off, the fingerprint of datasets made before it; on, another.
    assert "swap" not in random.to_dict()["solver"]
    swapped = tiny_spec(solver={"name": "lacam", "swap": True})
    assert swapped.fingerprint() != tiny_spec(solver={"name": "lacam"}).fingerprint()
    arrays, _ = generate_shard(swapped, swapped.shards()[0])
    assert arrays["starts"].shape[0] > 0
    # RHCR's window and horizon: in the fingerprint only where RHCR plans.
    assert "window" not in random.to_dict()["solver"]
    rhcr = tiny_spec(solver={"name": "rhcr"})
    assert rhcr.to_dict()["solver"]["window"] == 10
    assert rhcr.fingerprint() != tiny_spec(solver={"name": "rhcr", "window": 12}).fingerprint()


def test_refined_labels_are_the_same_cases_with_shorter_valid_plans():
    crowd = {"height": 10, "width": 10, "num_agents": 24}
    plain = tiny_spec(**crowd, solver={"name": "lacam", "swap": True})
    refined = tiny_spec(**crowd, solver={"name": "lacam", "swap": True, "refine_rounds": 30})
    assert "refine_rounds" not in plain.to_dict()["solver"]  # datasets made before it
    assert refined.fingerprint() != plain.fingerprint()
    before, _ = generate_shard(plain, plain.shards()[0])
    after, _ = generate_shard(refined, refined.shards()[0])
    for key in ("maps", "starts", "goals"):  # the same cases: only their plans change
        assert np.array_equal(before[key], after[key])
    assert (after["sum_of_costs"] <= before["sum_of_costs"]).all()
    assert after["sum_of_costs"].sum() < before["sum_of_costs"].sum()
    for case in range(len(after["starts"])):
        obstacles, paths = after["maps"][after["case_map"][case]], after["paths"][case]
        for step, (now, then) in enumerate(zip(paths, paths[1:])):
            assert not joint_move_conflicts(obstacles, now, then), (case, step)
        assert (paths[-1] == after["goals"][case]).all()
        assert (paths[0] == after["starts"][case]).all()


def test_rhcr_labels_are_valid_plans_no_worse_than_the_lower_bound():
    spec = tiny_spec(solver={"name": "rhcr", "fallback": "lacam", "window": 4, "horizon": 2})
    arrays, _ = generate_shard(spec, spec.shards()[0])
    assert set(arrays["solver"].tolist()) <= {SOLVER_CODES["rhcr"], SOLVER_CODES["lacam"]}
    assert not arrays["optimal"].any()
    for case in range(len(arrays["starts"])):
        obstacles = arrays["maps"][arrays["case_map"][case]]
        paths = arrays["paths"][case]
        for before, after in zip(paths, paths[1:]):
            assert not joint_move_conflicts(obstacles, before, after)
        assert (paths[-1] == arrays["goals"][case]).all()


def test_cases_are_valid_and_optimal(smoke_dataset):
    manifest = read_manifest(smoke_dataset)
    assert manifest["complete"] and manifest["missing_shards"] == []
    assert manifest["solver_stats"]["cases"] == 12
    for split, expected in (("train", 6), ("valid", 3), ("test", 3)):
        cases = load_split(smoke_dataset, split)
        assert len(cases) == expected == manifest["splits"][split]["cases"]
        for case in range(len(cases)):
            instance = cases.instance(case)
            assert cases.solver_name(case) == "cbs" and cases.optimal[case]
            paths = [cases.joint_path(case)[:, agent] for agent in range(cases.num_agents)]
            assert (
                check_paths(instance.grid.obstacles, instance.starts, instance.goals, paths) == []
            )
            assert cases.sum_of_costs[case] >= instance.lower_bounds().sum()
        ratios = [
            cases.sum_of_costs[case] / instance.lower_bounds().sum()
            for case in range(len(cases))
            for instance in [cases.instance(case)]
        ]
        quality = manifest["splits"][split]["sum_of_costs_over_lower_bound"]
        assert quality["mean"] == pytest.approx(np.mean(ratios), abs=1e-4) and quality["p50"] >= 1
    # Splits are by map: no map appears in two splits.
    maps = {
        split: {m.tobytes() for m in load_split(smoke_dataset, split).maps}
        for split in ("train", "valid", "test")
    }
    assert not (maps["train"] & maps["test"]) and not (maps["train"] & maps["valid"])


def test_same_seed_same_bytes_on_any_number_of_workers(smoke_dataset, tmp_path):
    spec = tiny_spec()
    generate_dataset(spec, tmp_path / "two", num_workers=2, progress=False)
    assert shard_hashes(tmp_path / "two") == shard_hashes(smoke_dataset)
    other_seed = DatasetSpec.from_dict(data_config("smoke"), seed=1)
    generate_dataset(other_seed, tmp_path / "seed1", num_workers=1, progress=False)
    assert set(shard_hashes(tmp_path / "seed1").values()).isdisjoint(
        shard_hashes(smoke_dataset).values()
    )


def test_rerun_skips_finished_shards_and_redoes_missing_ones(tmp_path):
    spec = tiny_spec()
    out = tmp_path / "data"
    generate_dataset(spec, out, num_workers=1, progress=False)
    before = shard_hashes(out)
    kept, removed = out / "train/shard-00000.npz", out / "valid/shard-00002.npz"
    os.utime(kept, (1, 1))  # an old mtime: a rewrite would change it
    removed.unlink()
    (out / "valid/.shard-00002.123.tmp.npz").write_bytes(b"half a shard from a killed run")
    assert read_manifest(out)["complete"]  # the manifest is only rewritten by a run
    generate_dataset(spec, out, num_workers=1, progress=False)
    assert os.stat(kept).st_mtime == 1
    assert shard_hashes(out) == before


def test_one_shard_at_a_time(tmp_path):
    spec = tiny_spec()
    out = tmp_path / "data"
    manifest = generate_dataset(spec, out, shards=[3], progress=False)
    assert [s["index"] for s in manifest["shards"]] == [3]
    assert not manifest["complete"] and manifest["missing_shards"] == [0, 1, 2]
    with pytest.raises(ValueError, match="out of range"):
        generate_dataset(spec, out, shards=[4], progress=False)


def test_other_config_in_the_same_folder_is_refused_untouched(smoke_dataset, tmp_path):
    out = tmp_path / "data"
    generate_dataset(tiny_spec(), out, shards=[0], progress=False)
    manifest_before = (out / "manifest.json").read_text()
    with pytest.raises(DatasetMismatchError, match="another config"):
        generate_dataset(tiny_spec(num_agents=4), out, progress=False)
    assert (out / "manifest.json").read_text() == manifest_before
    assert sorted(p.name for p in out.rglob("*.npz")) == ["shard-00000.npz"]
    assert json.loads(manifest_before)["shards"][0]["sha256"] == sha256_of(
        out / "train/shard-00000.npz"
    )


def test_a_budget_too_small_for_the_split_is_a_clear_config_error(tmp_path):
    spec = tiny_spec(num_agents=40, max_redraws=1,
                     solver={"name": "cbs", "node_limit": 1, "time_limit": 5})
    with pytest.raises(DatasetSpecError, match="failed on 2 draws in a row; raise solver"):
        generate_dataset(spec, tmp_path / "data", shards=[0], num_workers=1, progress=False)
    assert not list((tmp_path / "data").rglob("*.npz"))
