"""tokf-view: the page's encoding round trip (no browser), every producer's records, clear errors,
and the page itself in headless Chromium: stepping, its state, and a screenshot's pixels."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from support import run

from tokf.report import view
from tokf.report.animate import focus_edge_colours, parse_record
from tokf.report.browser import headless_chromium, missing_reason, next_frames, open_view
from tokf.world.lorr import write_problem
from tokf.world.turning import turning_step

MAP = ["........", ".@@.....", "........", "...@....", "........", "......@."]


def oneshot_record() -> dict:
    """6x8, 3 robots; robot 1 never reaches its goal; robot 2's path ends early."""
    return {
        "case_id": "tiny-0",
        "map_file": "maps/tiny.map",
        "map_rows": MAP,
        "starts": [[0, 0], [2, 0], [5, 5]],
        "goals": [[0, 3], [2, 5], [5, 4]],
        "paths": [
            [[0, 0], [0, 1], [0, 2], [0, 3], [0, 3]],
            [[2, 0], [2, 1], [2, 1], [2, 1], [2, 1]],
            [[5, 5], [5, 4]],
        ],
    }


def lifelong_record() -> dict:
    """2 robots, 8 steps; robot 0 reaches (0, 2) at step 2, (2, 2) at step 4; robot 1 waits."""
    return {
        "case_id": "life-0",
        "map_file": "",
        "map_rows": MAP,
        "starts": [[0, 0], [4, 7]],
        "goals": [[[0, 0, 2], [2, 2, 2], [4, 4, 5]], [[0, 4, 0]]],
        "goals_reached": [2, 0],
        "paths": [
            [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2], [3, 2], [4, 2], [4, 3], [4, 4]],
            [[4, 7]] * 9,
        ],
    }


def write_run(folder, records: list[dict], results: list[dict] | None = None) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    lines = "".join(json.dumps(record) + "\n" for record in records)
    (folder / "rollouts.jsonl").write_text(lines)
    if results is not None:
        keys = list(results[0])
        table = io.StringIO()
        table.write(",".join(keys) + "\n")
        for row in results:
            table.write(",".join(str(row[k]) for k in keys) + "\n")
        (folder / "results.csv").write_text(table.getvalue())


def test_encode_decode_round_trip_through_the_page(tmp_path):
    record = oneshot_record()
    replay = view.replay_from_record(record)
    page = view.write_view(replay, tmp_path / "view.html")
    text = page.read_text()
    assert "<script src" not in text and "http" not in text.split("tokf-data")[1]  # no network
    payload = view.read_payload(page)
    positions, orientations = view.decode_moves(payload["starts"], payload["moves"])
    _, _, _, expected = parse_record(record)
    assert orientations is None and (positions == expected).all()
    assert (payload["obstacles"] == np.array([[c != "." for c in row] for row in MAP])).all()
    assert [g.tolist() for g in payload["goals"]] == [[[0, 0, 3]], [[0, 2, 5]], [[0, 5, 4]]]
    assert payload["reached"].tolist() == [0, 1, 1, 2, 2]  # robots on their goal each step
    assert payload["numSteps"] == 5 and payload["numRobots"] == 3 and not payload["lifelong"]
    assert view.states_at(replay, 1) == ["moving", "moving", "goal"]
    assert view.states_at(replay, 4) == ["goal", "waiting", "goal"]
    assert view.states_at(replay, 4, stuck_steps=3) == ["goal", "stuck", "goal"]


def test_lifelong_goals_and_counts():
    replay = view.replay_from_record(lifelong_record())
    assert replay.lifelong and replay.reached.tolist() == [0, 0, 1, 1, 2, 2, 2, 2, 2]
    assert replay.reached[-1] == sum(lifelong_record()["goals_reached"])
    assert view.states_at(replay, 2)[0] == "goal"  # reaching (0, 2): given its next goal
    assert view.states_at(replay, 3)[0] == "moving"
    assert view.states_at(replay, 8, stuck_steps=5)[1] == "stuck"


def test_moves_that_are_not_one_step_are_refused():
    with pytest.raises(ValueError, match="robot 1 from step 0 to 1"):
        view.encode_moves(np.array([[[0, 0], [3, 3]], [[0, 1], [3, 5]]]))
    with pytest.raises(ValueError, match="robot 0"):  # a move that does not face its way
        view.encode_moves(np.array([[[0, 0]], [[0, 1]]]), np.array([[0], [1]]))
    positions = np.array([[[0, 0]], [[0, 0]], [[0, 1]], [[0, 1]], [[0, 1]]])
    headings = np.array([[1], [0], [0], [3], [0]])
    codes = view.encode_moves(positions, headings)
    assert codes[:, 0].tolist() == [view.COUNTER, 3, view.COUNTER, view.CLOCKWISE]
    decoded, turned = view.decode_moves(positions[0], codes, headings[0])
    assert (decoded == positions).all() and (turned == headings).all()


def lorr_run(tmp_path):
    """A LoRR-suite run folder: 3 turning robots on the 6x8 map, 12 steps of actions."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    map_file = tmp_path / "floor.map"
    map_file.write_text("type octile\nheight 6\nwidth 8\nmap\n" + "\n".join(MAP) + "\n")
    starts = np.array([[0, 0], [2, 0], [4, 4]])
    pool = np.array([[0, 3], [5, 3], [5, 0], [4, 0], [0, 0], [5, 1]])
    problem = write_problem(tmp_path / "problem", "tiny", map_file, 8, starts, pool)
    strings = ["F,F,F,R,W,F,C,F,F,W,W,W", "F,R,W,C,F,F,W,W,W,W,W,W", "F,F,R,R,F,F,F,W,W,W,W,W"]
    actions = np.array([[("F", "R", "C", "W").index(a) for a in s.split(",")] for s in strings]).T
    positions, facing = [starts], [np.zeros(3, dtype=np.int64)]
    for row in actions:
        moved, turned = turning_step(positions[-1], facing[-1], row)
        positions.append(moved)
        facing.append(turned)
    positions, facing = np.stack(positions), np.stack(facing)
    record = {
        "case_id": "tiny",
        "problem": str(problem),
        "map_file": str(map_file),
        "action_model": "turning",
        "starts": starts.tolist(),
        "actions": strings,
        # robot 0 stands on pool line 0 = (0, 3) at step 3 and is handed line 3 = (4, 0)
        "events": [
            [[0, 0, "assigned"], [0, 3, "finished"], [3, 3, "assigned"]],
            [[1, 0, "assigned"]],
            [[2, 0, "assigned"]],
        ],
        "goals_reached": [1, 0, 0],
    }
    write_run(tmp_path / "run", [record])
    return tmp_path / "run", positions, facing


def test_lorr_turning_records(tmp_path):
    run_dir, positions, facing = lorr_run(tmp_path)
    page = view.view_run(run_dir)
    assert page == run_dir / "view.html"
    payload = view.read_payload(page)
    assert payload["turning"] and payload["lifelong"]
    decoded, turned = view.decode_moves(
        payload["starts"], payload["moves"], payload["orientations0"]
    )
    assert (decoded == positions).all() and (turned == facing).all()
    assert [g.tolist() for g in payload["goals"]][0] == [[0, 0, 3], [3, 4, 0]]
    assert payload["reached"][-1] == 1


def test_run_folder_errors_are_clear(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such run folder"):
        view.view_run(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="rollouts.jsonl: missing"):
        view.view_run(tmp_path / "empty")
    write_run(tmp_path / "run", [oneshot_record()], [{"case_id": "tiny-0", "success": False}])
    with pytest.raises(ValueError, match="unknown case id 'nope'"):
        view.view_run(tmp_path / "run", case="nope")
    with pytest.raises(ValueError, match="out of range"):
        view.view_run(tmp_path / "run", case=3)


def test_command_takes_the_run_folder_first(tmp_path):
    write_run(tmp_path / "run", [oneshot_record(), lifelong_record()])
    done = run("tokf-view", str(tmp_path / "run"), "case=life-0")
    assert done.returncode == 0, done.stderr
    assert view.read_payload(tmp_path / "run" / "view.html")["caseId"] == "life-0"
    missing = run("tokf-view", f"run_dir={tmp_path / 'nowhere'}")
    assert missing.returncode == 2 and "nowhere" in missing.stderr
    assert "Traceback" not in missing.stderr


# --- the page in a browser ----------------------------------------------------------------

NO_BROWSER = missing_reason()


def hex_rgb(colour: str) -> tuple[int, int, int]:
    return tuple(int(colour[k : k + 2], 16) for k in (1, 3, 5))


def pixel(image, point: dict) -> tuple[int, int, int]:
    return image.getpixel((int(point["x"]), int(point["y"])))[:3]


@pytest.mark.skipif(NO_BROWSER is not None, reason=f"browser test: {NO_BROWSER}")
def test_page_in_headless_chromium(tmp_path):
    from PIL import Image

    rng = np.random.default_rng(3)
    height, width, robots, steps = 9, 12, 14, 30
    obstacles = rng.random((height, width)) < 0.12
    free = np.argwhere(~obstacles)
    cells = free[rng.choice(len(free), robots, replace=False)]
    paths = [cells]
    for _ in range(steps - 1):  # a random walk on free cells (the page does not check rules)
        move = rng.integers(0, 5, robots)
        target = paths[-1] + np.array([[-1, 0], [0, -1], [1, 0], [0, 1], [0, 0]])[move]
        inside = (target >= 0).all(1) & (target[:, 0] < height) & (target[:, 1] < width)
        target[~inside] = paths[-1][~inside]
        blocked = obstacles[target[:, 0], target[:, 1]]
        target[blocked] = paths[-1][blocked]
        paths.append(target)
    positions = np.stack(paths)
    goals = positions[-1].copy()
    goals[::3] = positions[10, ::3]  # some robots end off their goal, some stand on it early
    record = {
        "case_id": "browser-0",
        "map_rows": ["".join("@" if b else "." for b in row) for row in obstacles],
        "starts": positions[0].tolist(),
        "goals": goals.tolist(),
        "paths": positions.swapaxes(0, 1).tolist(),
    }
    replay = view.replay_from_record(record, comm_radius=4.0)
    page = view.write_view(replay, tmp_path / "view.html", stuck_steps=3)
    colours = {name: hex_rgb(colour) for name, colour in view.COLOURS.items()}
    with headless_chromium(900, 700) as driver:
        opened = open_view(driver, page)
        assert opened["error"] is None
        assert driver.execute_script("return tokfView.numSteps") == steps
        for target in (0, 1, 17, 29, 5):  # forwards, backwards across a keyframe boundary
            assert driver.execute_script("return tokfView.seek(arguments[0])", target) == target
            assert (
                driver.execute_script("return tokfView.positions()") == positions[target].tolist()
            )
        assert driver.execute_script("return tokfView.stepForward()") == 6
        assert driver.execute_script("return tokfView.stepBack(2)") == 4
        state = driver.execute_script("return [tokfView.step, tokfView.stateNames()]")
        assert state == [4, view.states_at(replay, 4, stuck_steps=3)]
        target = 12
        driver.execute_script("tokfView.seek(arguments[0]); tokfView.render()", target)
        expected = view.states_at(replay, target, stuck_steps=3)
        assert driver.execute_script("return tokfView.goalsReached()") == int(
            replay.reached[target]
        )
        next_frames(driver)
        image = Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")
        occupied = {tuple(cell) for cell in positions[target].tolist()}
        for robot, (r, c) in enumerate(positions[target].tolist()):
            point = driver.execute_script(
                "return tokfView.cellToPixel(arguments[0], arguments[1])", r, c
            )
            assert pixel(image, point) == colours[expected[robot]], (robot, r, c, expected[robot])
        for r in range(height):
            for c in range(width):
                if (r, c) in occupied:
                    continue
                point = driver.execute_script(
                    "return tokfView.cellToPixel(arguments[0], arguments[1])", r, c
                )
                want = colours["obstacle" if obstacles[r, c] else "free"]
                assert pixel(image, point) == want, (r, c)
        # zoomed out (5 px a cell): the robots are pixels of one bitmap, in the same colours
        driver.execute_script("tokfView.setView(5, 10, 10); tokfView.render()")
        next_frames(driver)
        image = Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")
        for robot, (r, c) in enumerate(positions[target].tolist()):
            point = driver.execute_script(
                "return tokfView.cellToPixel(arguments[0], arguments[1])", r, c
            )
            assert pixel(image, point) == colours[expected[robot]], (robot, r, c)
        # following a robot: its neighbours split as the TOKF layer splits them
        focus = 4
        neighbours = driver.execute_script(
            "tokfView.follow(arguments[0]); return tokfView.neighbours()", focus
        )
        sides = focus_edge_colours(positions[target], goals, focus, comm_radius=4.0)
        towards = sorted(j for j, colour in sides.items() if colour == "#2ca02c")
        assert sorted(neighbours["towards"]) == towards
        assert sorted(neighbours["behind"]) == sorted(set(sides) - set(towards))
        played = driver.execute_script("return tokfView.measure(0.5, 30)")
        assert played["frames"] > 5 and played["stepsPlayed"] > 0
        # a LoRR run: turning robots' cells, headings and next goals
        run_dir, lorr_positions, facing = lorr_run(tmp_path / "lorr")
        open_view(driver, view.view_run(run_dir))
        for target in (7, 2, 12):
            state = driver.execute_script(
                "const v = tokfView; v.seek(arguments[0]);"
                "return [v.positions(), v.orientations(), v.goals()[0], v.goalsReached()]",
                target,
            )
            assert state[0] == lorr_positions[target].tolist()
            assert state[1] == facing[target].tolist()
            assert state[2:] == ([[4, 0], 1] if target >= 3 else [[0, 3], 0])
