"""Instances: MovingAI .scen I/O, validation (one clear error per problem), sampling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tokf.world import GridMap, Instance, InvalidInstanceError, read_scen, sample_instance
from tokf.world import write_scen as write_scen_file

MAPS = Path(__file__).resolve().parents[3] / "shared" / "maps"  # shared/ beside the repo
SCEN = MAPS / "random-32-32-10-random-1.scen"
needs_shared_maps = pytest.mark.skipif(not SCEN.is_file(), reason="shared scenario not present")

ROWS = [
    "....@",
    ".@@.@",
    ".@...",
    "...@@",
    "@@@@.",  # (4, 4) is an unreachable pocket
]


def small_grid() -> GridMap:
    return GridMap.from_rows(ROWS)


def write_text(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def scen_line(sx: int, sy: int, gx: int, gy: int, name: str = "m.map", w: int = 5, h: int = 5):
    return f"0\t{name}\t{w}\t{h}\t{sx}\t{sy}\t{gx}\t{gy}\t1.0"


@pytest.fixture
def map_dir(tmp_path: Path) -> Path:
    small_grid().save_movingai(tmp_path / "m.map")
    return tmp_path


# --- reading the shared scenario ------------------------------------------------------------


@needs_shared_maps
def test_read_shared_scen_first_agents() -> None:
    instance = read_scen(SCEN, num_agents=5)
    assert instance.num_agents == 5
    assert instance.grid.shape == (32, 32)
    assert instance.map_file.endswith("random-32-32-10.map")
    # Line 2 of the file: "3 random-32-32-10.map 32 32 11 6 7 18 13.65685425":
    # start x=11 (column), y=6 (row); goal x=7, y=18.
    assert instance.starts[0].tolist() == [6, 11]
    assert instance.goals[0].tolist() == [18, 7]
    # Line 4: "5 ... 9 0 13 21 ...": start (row 0, col 9), goal (row 21, col 13).
    assert instance.starts[2].tolist() == [0, 9]
    assert instance.goals[2].tolist() == [21, 13]
    # The file's optimal length is octile; our 4-connected lower bound is the Manhattan-like
    # BFS distance, never shorter than the octile one.
    assert instance.lower_bounds()[0] >= 13


@needs_shared_maps
def test_read_shared_scen_prefix_agrees_with_more_agents() -> None:
    few = read_scen(SCEN, num_agents=10)
    many = read_scen(SCEN, num_agents=40)
    assert np.array_equal(many.starts[:10], few.starts)
    assert np.array_equal(many.goals[:10], few.goals)
    assert np.array_equal(many.first(10).starts, few.starts)
    with pytest.raises(InvalidInstanceError, match="asked for 41"):
        many.first(41)


def test_write_read_scen_round_trip(tmp_path: Path) -> None:
    grid = GridMap.random(9, 14, 0.15, np.random.default_rng(1))  # not square
    grid.save_movingai(tmp_path / "r.map")
    instance = sample_instance(grid, 12, np.random.default_rng(2))
    write_scen_file(instance, tmp_path / "r.scen", "r.map")
    lines = (tmp_path / "r.scen").read_text().splitlines()
    assert lines[0] == "version 1" and len(lines) == 13
    fields = lines[1].split("\t")
    assert fields[1:4] == ["r.map", "14", "9"]  # map name, width, height
    assert [int(f) for f in fields[4:8]] == [
        instance.starts[0, 1],
        instance.starts[0, 0],
        instance.goals[0, 1],
        instance.goals[0, 0],
    ]
    back = read_scen(tmp_path / "r.scen")
    assert back.grid == grid
    assert np.array_equal(back.starts, instance.starts)
    assert np.array_equal(back.goals, instance.goals)
    assert np.array_equal(back.lower_bounds(), instance.lower_bounds())
    assert np.array_equal(read_scen(tmp_path / "r.scen", num_agents=4).goals, instance.goals[:4])


def test_read_scen_with_explicit_map_path(tmp_path: Path, map_dir: Path) -> None:
    elsewhere = tmp_path / "sub"
    elsewhere.mkdir()
    scen = write_text(elsewhere / "s.scen", "version 1\n" + scen_line(0, 0, 3, 0) + "\n")
    with pytest.raises(FileNotFoundError):
        read_scen(scen)  # m.map is not beside the scenario
    instance = read_scen(scen, map_path=map_dir / "m.map")
    assert instance.starts.tolist() == [[0, 0]] and instance.goals.tolist() == [[0, 3]]


# --- one clear error per problem ------------------------------------------------------------


@pytest.mark.parametrize(
    ("starts", "goals", "words"),
    [
        ([[1, 1]], [[0, 0]], "agent 0's start (row 1, col 1) is on an obstacle"),
        ([[0, 0]], [[0, 4]], "agent 0's goal (row 0, col 4) is on an obstacle"),
        ([[5, 0]], [[0, 0]], "agent 0's start (row 5, col 0) is off the 5x5 map"),
        ([[0, 0]], [[0, -1]], "agent 0's goal (row 0, col -1) is off"),
        ([[0, 0], [0, 1], [0, 0]], [[2, 0], [3, 0], [0, 3]], "agents 0 and 2 share the start"),
        ([[0, 0], [0, 1]], [[2, 2], [2, 2]], "agents 0 and 1 share the goal (row 2, col 2)"),
        ([[0, 0], [0, 1]], [[2, 2], [4, 4]], "agent 1's goal (row 4, col 4) is unreachable"),
        ([[4, 4]], [[0, 0]], "unreachable from its start (row 4, col 4)"),
        ([[0, 0]], [[2, 2], [3, 0]], "1 starts but 2 goals"),
        (np.zeros((0, 2)), np.zeros((0, 2)), "at least one agent"),
    ],
)
def test_invalid_instances(starts, goals, words: str) -> None:
    with pytest.raises(InvalidInstanceError) as error:
        Instance(small_grid(), np.array(starts), np.array(goals), name="case7")
    assert words in str(error.value)
    assert str(error.value).startswith("case7:")


def test_valid_instance_and_lower_bounds() -> None:
    instance = Instance(small_grid(), [[0, 0], [2, 4]], [[2, 4], [0, 0]])
    assert instance.num_agents == 2
    assert instance.starts.dtype == np.int64 and instance.starts.shape == (2, 2)
    assert instance.lower_bounds().tolist() == [6, 6]


@pytest.mark.parametrize(
    ("body", "words"),
    [
        (scen_line(1, 1, 0, 0), "on an obstacle"),  # x=1, y=1 is (row 1, col 1)
        (scen_line(0, 0, 4, 0), "goal (row 0, col 4) is on an obstacle"),
        (scen_line(7, 0, 0, 0), "off the 5x5 map"),
        (scen_line(0, 0, 3, 0) + "\n" + scen_line(0, 0, 0, 2), "share the start"),
        (scen_line(0, 0, 3, 0) + "\n" + scen_line(1, 0, 3, 0), "share the goal"),
        (scen_line(0, 0, 4, 4), "unreachable"),
    ],
)
def test_invalid_scenarios(map_dir: Path, body: str, words: str) -> None:
    scen = write_text(map_dir / "bad.scen", "version 1\n" + body + "\n")
    with pytest.raises(InvalidInstanceError, match=words.replace("(", r"\(").replace(")", r"\)")):
        read_scen(scen)


def test_scen_too_few_lines(map_dir: Path) -> None:
    scen = write_text(
        map_dir / "s.scen",
        "version 1\n" + scen_line(0, 0, 3, 0) + "\n" + scen_line(0, 1, 0, 2) + "\n",
    )
    assert read_scen(scen, num_agents=2).num_agents == 2
    with pytest.raises(InvalidInstanceError, match="asked for 3 agents.*only 2"):
        read_scen(scen, num_agents=3)


@pytest.mark.parametrize(
    ("lines", "line_number", "words"),
    [
        ([scen_line(0, 0, 3, 0), "0\tm.map\t5\t5\t0\t1\t0"], 3, "expected 9"),
        ([scen_line(0, 0, 3, 0), "0\tm.map\t5\t5\ta\t1\t0\t2\t1.0"], 3, "invalid literal"),
        (["0\tm.map\t5\t5\t0\t0\t3\t0\tlong"], 2, "could not convert"),
    ],
)
def test_malformed_scen_line_names_file_and_line(
    map_dir: Path, lines: list[str], line_number: int, words: str
) -> None:
    scen = write_text(map_dir / "bad.scen", "version 1\n" + "\n".join(lines) + "\n")
    with pytest.raises(InvalidInstanceError) as error:
        read_scen(scen)
    assert f"{scen}:{line_number}:" in str(error.value)
    assert words in str(error.value)


def test_malformed_scen_header_and_empty(map_dir: Path) -> None:
    with pytest.raises(InvalidInstanceError, match=":1: expected 'version 1'"):
        read_scen(write_text(map_dir / "a.scen", scen_line(0, 0, 3, 0) + "\n"))
    with pytest.raises(InvalidInstanceError, match="no agents"):
        read_scen(write_text(map_dir / "b.scen", "version 1\n\n"))
    with pytest.raises(FileNotFoundError):
        read_scen(map_dir / "missing.scen")


def test_scen_map_size_mismatch(map_dir: Path) -> None:
    scen = write_text(map_dir / "s.scen", "version 1\n" + scen_line(0, 0, 3, 0, w=6, h=5) + "\n")
    with pytest.raises(InvalidInstanceError, match=r"5x6 \(HxW\).*5x5"):
        read_scen(scen)


def test_scen_naming_two_maps(map_dir: Path) -> None:
    body = scen_line(0, 0, 3, 0) + "\n" + scen_line(0, 1, 0, 2, name="other.map")
    with pytest.raises(InvalidInstanceError, match="several maps"):
        read_scen(write_text(map_dir / "s.scen", "version 1\n" + body + "\n"))


# --- sampling -------------------------------------------------------------------------------


def test_sample_instance_uses_largest_component_only() -> None:
    rows = [
        "..@......",
        "..@......",
        "@@@......",
        "..@@@@@@@",
        "..@......",
    ]
    grid = GridMap.from_rows(rows)
    component = grid.largest_component()
    for seed in range(20):
        instance = sample_instance(grid, 8, np.random.default_rng(seed))
        assert instance.num_agents == 8
        for cells in (instance.starts, instance.goals):
            assert component[cells[:, 0], cells[:, 1]].all()
            assert len({tuple(c) for c in cells.tolist()}) == 8


def test_sample_instance_seeded_and_covers_component() -> None:
    grid = GridMap.random(12, 12, 0.2, np.random.default_rng(0))
    a = sample_instance(grid, 30, np.random.default_rng(9))
    b = sample_instance(grid, 30, np.random.default_rng(9))
    assert np.array_equal(a.starts, b.starts) and np.array_equal(a.goals, b.goals)
    size = int(grid.largest_component().sum())
    full = sample_instance(grid, size, np.random.default_rng(1))  # every cell used once
    assert len({tuple(c) for c in full.starts.tolist()}) == size
    with pytest.raises(InvalidInstanceError, match="too few"):
        sample_instance(grid, size + 1, np.random.default_rng(1))
