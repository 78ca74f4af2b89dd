"""The rollout animation: a valid GIF, the right focus and case, and the TOKF edge colours."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tokf.report import animate
from tokf.report.animate import (
    BACKWARDS_COLOUR,
    TOWARDS_COLOUR,
    animate_from_eval,
    animate_rollout,
    choose_case,
    focus_edge_colours,
    verdict,
)
from tokf.world import communication_graph

MAP = ["......", ".@@...", "......", "......", "...@..", "......"]
FPS = 4
FRAME_MS = 1000 // FPS
HOLD = round(animate.HOLD_S * FPS)


def record(case_id: str = "tiny-0", stuck: bool = True) -> dict:
    """6x6, 3 agents, 4 steps; agent 1 never reaches its goal when ``stuck``; agent 2's path
    ends early (it then stays on its goal)."""
    second = [[2, 0], [2, 1], [2, 1], [2, 1]] if stuck else [[2, 2], [2, 3], [2, 4], [2, 5]]
    return {
        "case_id": case_id,
        "map_file": "",
        "map_rows": MAP,
        "starts": [[0, 0], second[0], [5, 5]],
        "goals": [[0, 3], [2, 5], [5, 4]],
        "paths": [[[0, 0], [0, 1], [0, 2], [0, 3]], second, [[5, 5], [5, 4]]],
    }


def frame_units(gif: Path) -> tuple[int, int]:
    """(frames stored, frames shown): Pillow merges identical consecutive frames, such as the
    held last one, into one longer frame, so the shown count is total duration / frame time."""
    with Image.open(gif) as image:
        assert image.format == "GIF"
        durations = []
        for index in range(image.n_frames):
            image.seek(index)
            durations.append(image.info["duration"])
        return image.n_frames, sum(durations) // FRAME_MS


def test_gif_frames_and_no_temp_left(tmp_path):
    out = animate_rollout(record(), tmp_path / "sub" / "a.gif", fps=FPS, title="t")
    assert out == tmp_path / "sub" / "a.gif"
    stored, shown = frame_units(out)
    steps = 4
    assert shown == steps + HOLD  # every step once, then the last held ~1.5 s
    assert steps <= stored <= steps + HOLD
    assert [p.name for p in out.parent.iterdir()] == ["a.gif"]


def test_failed_write_leaves_old_file_and_no_temp(tmp_path, monkeypatch):
    out = tmp_path / "a.gif"
    out.write_bytes(b"old")

    def broken(self, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(animate.PillowWriter, "grab_frame", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        animate_rollout(record(), out)
    assert out.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]


def test_default_focus_is_the_failed_agent():
    _, _, goals, positions = animate.parse_record(record())
    assert animate.default_focus(positions, goals) == 1
    _, _, goals, positions = animate.parse_record(record(stuck=False))
    assert animate.default_focus(positions, goals) == 0


def test_bad_record_and_focus(tmp_path):
    with pytest.raises(ValueError, match="paths"):
        animate_rollout({k: v for k, v in record().items() if k != "paths"}, tmp_path / "x.gif")
    with pytest.raises(ValueError, match="focus_agent 3"):
        animate_rollout(record(), tmp_path / "x.gif", focus_agent=3)
    assert not list(tmp_path.iterdir())


def test_towards_colours_match_communication_graph():
    # Agent 0 at (5, 5) heads right to (5, 9): its towards half-plane is col >= 5.
    positions = np.array([[5, 5], [5, 7], [5, 3], [2, 5], [7, 4], [5, 15]])
    goals = np.array([[5, 9], [0, 0], [0, 1], [0, 2], [0, 3], [0, 4]])
    expected = {
        1: TOWARDS_COLOUR,  # ahead
        2: BACKWARDS_COLOUR,  # behind
        3: TOWARDS_COLOUR,  # on the boundary: (p_j - p_i) . (g_i - p_i) = 0 counts as towards
        4: BACKWARDS_COLOUR,  # behind and below
    }  # agent 5 is 10 cells away, beyond comm_radius 7
    assert focus_edge_colours(positions, goals, 0, comm_radius=7.0) == expected
    graph = communication_graph(positions, goals, 7.0)
    incoming = graph.edge_index[1] == 0
    flags = dict(zip(graph.edge_index[0, incoming].tolist(), graph.towards[incoming].tolist()))
    assert {j: animate.side_colour(t) for j, t in flags.items()} == expected
    # On its goal an agent has no direction: every neighbour counts as towards (SPEC §3).
    goals[0] = positions[0]
    assert set(focus_edge_colours(positions, goals, 0).values()) == {TOWARDS_COLOUR}


def write_eval(folder: Path, rows: list[tuple[dict, bool, bool]]) -> Path:
    """An evaluation folder from (record, success, deadlock) triples."""
    folder.mkdir(parents=True, exist_ok=True)
    lines = [json.dumps(rec) for rec, _, _ in rows]
    (folder / "rollouts.jsonl").write_text("\n".join(lines) + "\n")
    with (folder / "results.csv").open("w", newline="") as table:
        writer = csv.DictWriter(table, fieldnames=["case_id", "success", "deadlock", "makespan"])
        writer.writeheader()
        for rec, success, deadlock in rows:
            steps = max(len(p) for p in rec["paths"]) - 1
            writer.writerow(
                {
                    "case_id": rec["case_id"],
                    "success": success,
                    "deadlock": deadlock,
                    "makespan": steps,
                }
            )
    return folder


def test_case_selection(tmp_path):
    short = record("ok-short", stuck=False)
    long = record("ok-long", stuck=False)
    long["paths"][0] = long["paths"][0] + [[0, 3]] * 3
    timeout, deadlock = record("timeout"), record("deadlock")
    records, results = animate.read_eval(
        write_eval(
            tmp_path / "e1",
            [(short, True, False), (timeout, False, False), (deadlock, False, True)],
        )
    )
    assert choose_case(records, results, None) == 2  # a deadlock before other failures
    assert choose_case(records, results, "timeout") == 1
    assert choose_case(records, results, 0) == 0
    assert choose_case(records, results, "1") == 1
    assert choose_case(records, results, -1) == 2
    with pytest.raises(ValueError, match="unknown case id 'nope'"):
        choose_case(records, results, "nope")
    with pytest.raises(ValueError, match="out of range"):
        choose_case(records, results, 3)
    records, results = animate.read_eval(
        write_eval(tmp_path / "e2", [(short, True, False), (timeout, False, False)])
    )
    assert choose_case(records, results, None) == 1  # no deadlock: the first failure
    records, results = animate.read_eval(
        write_eval(tmp_path / "e3", [(short, True, False), (long, True, False)])
    )
    assert choose_case(records, results, None) == 1  # all succeed: the longest


def test_animate_from_eval_and_errors(tmp_path):
    folder = write_eval(
        tmp_path / "eval", [(record("ok", stuck=False), True, False), (record("dl"), False, True)]
    )
    out = animate_from_eval(folder, tmp_path / "out.gif", fps=FPS)
    assert frame_units(out)[1] == 4 + HOLD
    with pytest.raises(FileNotFoundError, match="no such evaluation folder"):
        animate_from_eval(tmp_path / "missing", tmp_path / "x.gif")
    with pytest.raises(ValueError, match="unknown case id"):
        animate_from_eval(folder, tmp_path / "x.gif", case="nope")
    (folder / "results.csv").unlink()
    with pytest.raises(FileNotFoundError, match="results.csv"):
        animate_from_eval(folder, tmp_path / "x.gif")
    (folder / "rollouts.jsonl").unlink()
    with pytest.raises(FileNotFoundError, match="rollouts.jsonl"):
        animate_from_eval(folder, tmp_path / "x.gif")
    assert not (tmp_path / "x.gif").exists()


def test_verdict_from_csv_strings():
    assert verdict({"success": "True", "deadlock": "False"}) == "SUCCESS"
    assert verdict({"success": "False", "deadlock": "True"}) == "FAILED (deadlock)"
    assert verdict({"success": False, "deadlock": False}) == "FAILED (time limit)"


class Idle:
    """Every agent idles: a deadlock once the window has passed."""

    def reset(self, obstacles, goals):
        self.shape = np.asarray(goals).shape[:2]

    def act(self, positions):
        return np.full(self.shape, 4)


def test_real_evaluation_outputs(tmp_path):
    # The files tokf-evaluate writes, from a real rollout: format, verdict and focus agree.
    from tokf.rollout.evaluate import EvalCase, run_cases, write_outputs

    obstacles = np.array([[ch == "@" for ch in row] for row in MAP])
    case = EvalCase(
        case_id="idle-0",
        map_name="tiny",
        map_file="",
        obstacles=obstacles,
        starts=np.array([[0, 3], [2, 0], [5, 5]]),
        goals=np.array([[0, 3], [2, 5], [5, 4]]),
        makespan_opt=5,
        flowtime_opt=6,
        max_steps=7,
    )
    write_outputs(tmp_path / "eval", [case], run_cases(Idle(), [case], progress=False))
    records, results = animate.read_eval(tmp_path / "eval")
    assert verdict(results["idle-0"]) == "FAILED (deadlock)"
    _, _, goals, positions = animate.parse_record(records[0])
    assert animate.default_focus(positions, goals) == 1
    out = animate_from_eval(tmp_path / "eval", tmp_path / "idle.gif", fps=FPS)
    assert frame_units(out)[1] == len(positions) + HOLD


def lifelong_record(case_id: str = "ll-0", second_reaches: int = 1) -> dict:
    """Two robots, 5 steps, goals given at the step they were handed out (tokf-evaluate
    mode=lifelong's record): robot 0 reaches (0, 2) at step 2 and gets (0, 0)."""
    return {
        "case_id": case_id,
        "map_file": "",
        "map_rows": MAP,
        "starts": [[0, 0], [5, 5]],
        "goals": [[[0, 0, 2], [2, 0, 0]], [[0, 5, 3], [4, 2, 2]][: 1 + second_reaches]],
        "goals_reached": [1, second_reaches],
        "paths": [
            [[0, 0], [0, 1], [0, 2], [0, 1], [0, 0]],
            [[5, 5], [5, 4], [5, 3], [4, 3], [3, 3]],
        ],
    }


def test_lifelong_goals_follow_the_steps_they_were_given(tmp_path):
    timeline = animate.goals_over_time(lifelong_record(), 5)
    assert timeline[:2, 0].tolist() == [[0, 2], [0, 2]] and timeline[2:, 0].tolist() == [[0, 0]] * 3
    assert timeline[:4, 1].tolist() == [[5, 3]] * 4 and timeline[4, 1].tolist() == [2, 2]
    _, _, first, _ = animate.parse_record(lifelong_record())
    assert first.tolist() == [[0, 2], [5, 3]]
    one_shot = animate.goals_over_time(record(), 3)
    assert (one_shot == np.array(record()["goals"])).all()
    stored, shown = frame_units(animate_rollout(lifelong_record(), tmp_path / "l.gif", fps=FPS))
    assert shown == 5 + HOLD
    assert verdict({"case_id": "ll-0", "throughput": "0.4"}) == "throughput 0.400"


def test_a_lifelong_evaluation_draws_its_weakest_case_by_default():
    records = [lifelong_record("ll-0"), lifelong_record("ll-1", second_reaches=0)]
    assert choose_case(records, {}, None) == 1
