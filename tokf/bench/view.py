"""``tokf-view`` at scale: the page of a synthetic lifelong run, its size, and how it plays.

    python -m tokf.bench view [--robots 10000] [--steps 5000] [--height 140] [--width 500]
        [--random-share 0.25] [--seconds 5] [--speed 60] [--out outputs/bench/view.html]
        [--json FILE] [--no-browser]

A synthetic lifelong rollout (no planner: writing and playing the page is what is timed): a
random map (10% obstacles; by default LoRR's warehouse size, 140 x 500, with its 10,000
robots), each robot given random goals and moving greedily towards its goal (a random move one
step in four, a wait one in four; ``--random-share 1``: a pure random walk, the file's worst
case), moves that would put two robots in one cell undone (swaps left in: the page checks no
rule), a robot on its goal given the next at once.

Then the page (:func:`tokf.report.view.write_view`): the file's size and the time to write it;
and in headless Chromium (Debian's ``chromium``, Selenium): the time to open it (parse,
inflate, every keyframe), the frame rate while it plays (``--speed`` steps a second, every
frame drawn; the page's ``requestAnimationFrame`` intervals) with the whole map in view
(``fit``: robots as pixels of one bitmap), at 8 px a cell (``squares``: each robot in view a
square, the most the page draws one by one) and at 12 px a cell following a robot
(``zoomed``), and a seek's time to random steps. ``--json FILE`` also writes the figures.
Frame rates on a shared machine read low where other jobs take its cores.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

MOVES = np.array([[-1, 0], [0, -1], [1, 0], [0, 1], [0, 0]], dtype=np.int64)  # world's, stay 4


def synthetic_lifelong(
    robots: int, steps: int, height: int, width: int, seed: int = 0, random_share: float = 0.25
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
    """``(obstacles, starts, moves, goals)`` of a synthetic lifelong run (module docstring;
    ``random_share`` of the moves random, as many waits up to a half, the rest greedy):
    ``moves`` ``(steps - 1) x N`` move codes, ``goals[i]`` ``K x 3`` ``(t, row, col)``."""
    waits = min(random_share, 1.0 - random_share)
    rng = np.random.default_rng(seed)
    obstacles = rng.random((height, width)) < 0.10
    free = np.argwhere(~obstacles)
    if robots > len(free):
        raise ValueError(f"{robots} robots for {len(free)} free cells")
    here = free[rng.choice(len(free), robots, replace=False)]
    starts = here.copy()
    goal = free[rng.integers(len(free), size=robots)]
    given: list[list[tuple[int, int, int]]] = [[(0, r, c)] for r, c in goal.tolist()]
    moves = np.empty((steps - 1, robots), dtype=np.uint8)
    blocked = np.pad(obstacles, 1, constant_values=True)  # off the map counts as blocked
    index = np.arange(robots)
    for t in range(steps - 1):
        delta = goal - here
        greedy = np.where(
            np.abs(delta[:, 0]) >= np.abs(delta[:, 1]),
            np.where(delta[:, 0] < 0, 0, 2),
            np.where(delta[:, 1] < 0, 1, 3),
        )
        roll = rng.random(robots)
        code = np.where(roll < random_share, rng.integers(0, 5, robots), greedy)
        code = np.where((roll >= random_share) & (roll < random_share + waits), 4, code)
        code[(delta == 0).all(1)] = 4
        target = here + MOVES[code]
        code[blocked[target[:, 0] + 1, target[:, 1] + 1]] = 4
        while True:  # two robots in one cell: the movers there stay, until none is left
            target = here + MOVES[code]
            cell = target[:, 0] * width + target[:, 1]
            crowded = np.bincount(cell, minlength=height * width)[cell] > 1
            clash = crowded & (code != 4)
            if not clash.any():
                break
            code[clash] = 4
        moves[t] = code
        here = target
        arrived = index[(here == goal).all(1)]
        if len(arrived):
            goal[arrived] = free[rng.integers(len(free), size=len(arrived))]
            for robot, (r, c) in zip(arrived.tolist(), goal[arrived].tolist()):
                given[robot].append((t + 1, r, c))
    return obstacles, starts, moves, [np.array(rows, dtype=np.int64) for rows in given]


def measure_in_browser(page: Path, seconds: float, speed: float) -> dict:
    """Open ``page`` in headless Chromium and measure it (module docstring)."""
    from tokf.report.browser import headless_chromium, open_view

    with headless_chromium(1280, 860) as driver:
        started = time.perf_counter()
        opened = open_view(driver, page, timeout_s=300)
        figures = {"open_s": time.perf_counter() - started, "page_ready_ms": opened["load_ms"]}
        figures["whole_map"] = driver.execute_script(
            "tokfView.seek(0); tokfView.fit(); return tokfView.view()"
        )
        figures["fit"] = driver.execute_async_script(
            "const done = arguments[arguments.length - 1];"
            "tokfView.measure(arguments[0], arguments[1]).then(done);",
            seconds,
            speed,
        )
        for name, scale, focus in (("squares", 8, -1), ("zoomed", 12, 0)):
            figures[name] = driver.execute_async_script(
                """
                const done = arguments[arguments.length - 1], v = tokfView, s = arguments[2];
                v.seek(1000 % v.numSteps); v.follow(arguments[3]);
                const w = v.view();
                let [r, c] = [v.height / 2, v.width / 2];
                if (arguments[3] >= 0) [r, c] = v.positions()[arguments[3]];
                v.setView(s, w.width / 2 - (c + 0.5) * s, w.height / 2 - (r + 0.5) * s);
                v.measure(arguments[0], arguments[1]).then(done);
                """,
                seconds,
                speed,
                scale,
                focus,
            )
        figures["seek_ms"] = driver.execute_script(
            """
            const v = tokfView, times = [];
            let x = 12345;
            for (let k = 0; k < 40; k++) {
              x = (x * 1103515245 + 12345) % 2147483648;
              const t = x % v.numSteps, started = performance.now();
              v.seek(t); v.render();
              times.push(performance.now() - started);
            }
            times.sort((a, b) => a - b);
            return {median: times[20], max: times[39]};
            """
        )
        figures["user_agent"] = driver.execute_script("return navigator.userAgent")
    return figures


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m tokf.bench view", description=__doc__)
    parser.add_argument("--robots", type=int, default=10_000)
    parser.add_argument("--steps", type=int, default=5_000)
    parser.add_argument("--height", type=int, default=140)
    parser.add_argument("--width", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--random-share", type=float, default=0.25, help="1: a pure random walk (the largest file)"
    )
    parser.add_argument("--seconds", type=float, default=5.0, help="each frame-rate measure")
    parser.add_argument("--speed", type=float, default=60.0, help="steps a second while played")
    parser.add_argument("--out", default="outputs/bench/view.html")
    parser.add_argument("--json", default=None, help="also write the figures here")
    parser.add_argument("--no-browser", action="store_true", help="write the page only")
    args = parser.parse_args(argv)
    from tokf.report.view import Replay, write_view

    started = time.perf_counter()
    obstacles, starts, moves, goals = synthetic_lifelong(
        args.robots, args.steps, args.height, args.width, args.seed, args.random_share
    )
    generated_s = time.perf_counter() - started
    given = np.concatenate([g[1:, 0] for g in goals])
    reached = np.cumsum(np.bincount(given, minlength=args.steps))[: args.steps]
    replay = Replay(
        case_id=f"synthetic-{args.robots}x{args.steps}",
        obstacles=obstacles,
        starts=starts,
        moves=moves,
        goals=goals,
        reached=reached,
        lifelong=True,
        title=f"tokf.bench view: {args.robots} robots, {args.steps} steps",
    )
    started = time.perf_counter()
    page = write_view(replay, args.out)
    figures = {
        "robots": args.robots,
        "steps": args.steps,
        "map": f"{args.height}x{args.width}",
        "goals_reached": int(reached[-1]),
        "generate_s": round(generated_s, 1),
        "write_s": round(time.perf_counter() - started, 1),
        "file_mb": round(page.stat().st_size / 1e6, 1),
    }
    log.info(
        "%d robots, %d steps on %s: %d goals reached (synthetic, %.1f s); page %s: %.1f MB, "
        "written in %.1f s",
        args.robots,
        args.steps,
        figures["map"],
        figures["goals_reached"],
        generated_s,
        page,
        figures["file_mb"],
        figures["write_s"],
    )
    if not args.no_browser:
        browser = measure_in_browser(page, args.seconds, args.speed)
        figures.update(browser)
        for name in ("fit", "squares", "zoomed"):
            row = browser[name]
            log.info(
                "%-7s %5.1f fps over %.1f s (%d frames; interval p50 %.1f ms, p95 %.1f ms, "
                "max %.1f ms; drawing mean %.1f ms, p95 %.1f ms; %d steps played)",
                name,
                row["fps"],
                row["seconds"],
                row["frames"],
                row["intervalP50Ms"],
                row["intervalP95Ms"],
                row["intervalMaxMs"],
                row["drawMeanMs"],
                row["drawP95Ms"],
                row["stepsPlayed"],
            )
        log.info(
            "opened in %.1f s (page ready %.0f ms after navigation); whole map at %.2f px a "
            "cell; seek to a random step median %.1f ms, max %.1f ms; %s",
            browser["open_s"],
            browser["page_ready_ms"] or float("nan"),
            browser["whole_map"]["scale"],
            browser["seek_ms"]["median"],
            browser["seek_ms"]["max"],
            browser["user_agent"],
        )
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
