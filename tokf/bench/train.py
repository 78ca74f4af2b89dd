"""Training and rollout benchmarks: agent-samples/s, agent-steps/s, peak memory.

    python -m tokf.bench train [--threads 2] [--steps 30] [--side-by-side]

Training: forward + backward + Adam step at a batch of 64 cases-at-a-step (10 agents each,
so 640 agent-samples), per model family, on batches drawn from an ExpertStepStore over random
20x20 expert plans, and per family on a crowd's batch (8 joint states of 150 robots);
variants of the default model side by side: eager fp32, channels_last, bf16 autocast,
torch.compile. Loader: the cost of assembling one batch. Rollout: the
decentralized rollout of TOKF K=3 (observations + graph + forward + shielding) at 10 agents x
256 cases on 20x20 and 100 agents x 16 cases on 32x32. Peak RSS of each part is measured in
a fresh subprocess.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

BATCH = 64


def _store(num_cases: int = 64, seed: int = 0):
    from tokf.data.steps import ExpertStepStore
    from tokf.expert import solve
    from tokf.world import GridMap, pad_paths, sample_instance

    rng = np.random.default_rng(seed)
    store = ExpertStepStore()
    while store.num_cases < num_cases:
        grid = GridMap.random(20, 20, 0.1, rng)
        instance = sample_instance(grid, 10, rng)
        solution = solve(instance, time_limit=5)
        store.add(grid.obstacles, pad_paths(solution.paths), instance.goals)
    return store


def _timed(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def train_throughput(
    graph: str,
    hops: int,
    variant: str,
    steps: int,
    store,
    device: str = "cpu",
    model_options: dict | None = None,
) -> float:
    """Agent-samples per second of a full optimisation step on ``device`` (``model_options``:
    more of ``build_policy``'s keywords)."""
    from tokf.models.policy import build_policy

    device = torch.device(device)
    model = build_policy(graph=graph, hops=hops, **(model_options or {})).to(device)
    if variant in ("channels_last", "bf16+channels_last"):
        model = model.to(memory_format=torch.channels_last)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    forward = model
    if variant == "compile":
        forward = torch.compile(model)
    autocast = (
        torch.autocast(device.type, dtype=torch.bfloat16)
        if variant.startswith("bf16")
        else contextlib.nullcontext()
    )
    rng = np.random.default_rng(0)
    batches = [
        store[rng.choice(len(store), BATCH, replace=False).tolist()].to(device) for _ in range(4)
    ]
    if "channels_last" in variant:
        for b in batches:
            b.x = b.x.float().contiguous(memory_format=torch.channels_last)

    def step(batch):
        with autocast:
            logits = forward(batch)
            loss = torch.nn.functional.cross_entropy(logits.float(), batch.y)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if device.type == "cuda":  # kernels run asynchronously: time the work, not its launch
            torch.cuda.synchronize(device)

    for batch in batches:  # warm-up (and compilation)
        step(batch)
    counter = iter(range(10**9))
    seconds = _timed(lambda: step(batches[next(counter) % len(batches)]), steps)
    return BATCH * 10 / seconds


def crowd_step_seconds(
    graph: str,
    hops: int,
    steps: int,
    model_options: dict | None = None,
    states: int = 8,
    robots: int = 150,
    degree: int = 17,
) -> float:
    """Median seconds of one training step (forward, backward, Adam) on ``states`` joint states
    of ``robots`` each (``recipe=dense``'s batch: 8 states of 150 robots), the cost-to-go
    observation, each robot hearing ``degree`` random neighbours of its state (17: the mean at
    the start of ``data=dense``'s 150-robot cases). Where the graph part's cost shows: every
    neighbour sends (attention samples none), unlike the 10-robot batches above."""
    from torch_geometric.data import Data

    from tokf.models.policy import build_policy

    generator = torch.Generator().manual_seed(0)
    nodes = states * robots
    x = torch.randint(0, 2, (nodes, 4, 11, 11), generator=generator, dtype=torch.uint8)
    target = torch.arange(nodes).repeat_interleave(degree)
    offset = torch.randint(1, robots, (nodes * degree,), generator=generator)
    source = target // robots * robots + (target % robots + offset) % robots  # same state
    towards = torch.rand(source.numel(), generator=generator) < 0.5
    displacement = torch.randint(-5, 6, (source.numel(), 2), generator=generator)  # intent round
    data = Data(
        x=x, edge_index=torch.stack([source, target]), towards=towards, displacement=displacement
    )
    model = build_policy(graph=graph, hops=hops, cost_to_go=True, **(model_options or {}))
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)

    def step() -> None:
        optimizer.zero_grad()
        model(data).logsumexp(-1).sum().backward()
        optimizer.step()

    step()  # warm-up
    return _timed(step, steps)


def loader_seconds(store, repeats: int = 50) -> float:
    rng = np.random.default_rng(1)
    return _timed(lambda: store[rng.choice(len(store), BATCH, replace=False).tolist()], repeats)


def rollout_throughput(
    num_agents: int, num_cases: int, size: int, steps: int, policy=None
) -> float:
    """Agent-steps per second of the batched decentralized rollout of ``policy`` (default:
    TOKF K=3, untrained, argmax + naive shield)."""
    from tokf.models.policy import build_policy
    from tokf.rollout.policy import LearnedPolicy
    from tokf.rollout.rollout import rollout
    from tokf.world import GridMap, sample_instance

    rng = np.random.default_rng(0)
    grids = [GridMap.random(size, size, 0.1, rng) for _ in range(num_cases)]
    instances = [sample_instance(g, num_agents, rng) for g in grids]
    policy = policy or LearnedPolicy(build_policy("tokf_sage", hops=3))
    arguments = (
        policy,
        np.stack([g.obstacles for g in grids]),
        np.stack([i.starts for i in instances]),
        np.stack([i.goals for i in instances]),
        np.full(num_cases, steps),
    )
    rollout(*arguments[:4], np.full(num_cases, 2))  # warm-up
    seconds = _timed(lambda: rollout(*arguments), 3)
    # Agent-steps actually taken: a case that succeeds early stops (and leaves the batch).
    taken = sum(outcome.steps for outcome in rollout(*arguments)) * num_agents
    return taken / seconds


def _peak_rss_mb() -> float:
    """This process's peak resident memory. VmHWM, not ru_maxrss: Linux carries ru_maxrss
    across exec, so a child started from a big parent would report the parent's peak."""
    status = Path("/proc/self/status")
    if status.exists():
        for line in status.read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _child(part: str, threads: int, steps: int) -> dict:
    torch.set_num_threads(threads)
    if part == "train_default":  # what tokf-train runs on CPU: bf16 autocast + channels-last
        return {"rate": train_throughput("tokf_sage", 3, "bf16+channels_last", steps, _store())}
    if part == "train":
        store = _store(16)
        rate = train_throughput("tokf_sage", 3, "fp32", steps, store)
        return {"rate": rate, "peak_rss_mb": _peak_rss_mb()}
    rate = rollout_throughput(100, 16, 32, steps)
    return {"rate": rate, "peak_rss_mb": _peak_rss_mb()}


def _launch(part: str, threads: int, steps: int) -> subprocess.Popen:
    command = [sys.executable, "-m", "tokf.bench.train", "--child", part]
    command += ["--threads", str(threads), "--steps", str(steps)]
    return subprocess.Popen(command, stdout=subprocess.PIPE, text=True)


def _rate(process: subprocess.Popen) -> float:
    output, _ = process.communicate()
    if process.returncode:
        raise RuntimeError(f"benchmark child failed with status {process.returncode}")
    return json.loads(output.strip().splitlines()[-1])["rate"]


def side_by_side(steps: int) -> None:
    """Is one run with 2 threads or two 1-thread runs at once the better use of 2 cores?

    Measures the training step only (tokf_sage K=3, the CPU default precision and layout);
    an epoch also runs validation rollouts and the online expert, mostly single-threaded, which
    side-by-side runs overlap as well.
    """
    one = _rate(_launch("train_default", 2, steps))
    pair = [_launch("train_default", 1, steps) for _ in range(2)]
    rates = [_rate(process) for process in pair]
    print("training step, tokf_sage K=3, bf16 + channels-last, agent-samples/s:")
    print(f"  one process, 2 threads:        {one:8,.0f}")
    each = " + ".join(f"{rate:,.0f}" for rate in rates)
    print(f"  two processes, 1 thread each:  {sum(rates):8,.0f} ({each})")
    print(f"  ratio (two / one):             {sum(rates) / one:8.2f}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--steps", type=int, default=20, help="timed steps per measurement")
    parser.add_argument(
        "--side-by-side",
        action="store_true",
        help="only: one 2-thread training process vs two 1-thread ones at once (aggregate)",
    )
    parser.add_argument(
        "--child", choices=["train", "train_default", "rollout"], help=argparse.SUPPRESS
    )
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(_child(args.child, args.threads, args.steps)))
        return
    if args.side_by_side:
        side_by_side(args.steps)
        return
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} threads, batch {BATCH} cases x 10 agents")
    store = _store()
    print("\ntraining throughput, agent-samples/s (median step, fp32 eager):")
    families = [("none", 1, {}), ("gso", 3, {}), ("sage", 2, {}), ("sage", 3, {})]
    families += [("tokf_sage", 3, {}), ("gat", 3, {}), ("gat", 3, {"attention_heads": 4})]
    families += [("none", 1, {"intent_round": True}), ("tokf_sage", 3, {"intent_round": True})]
    names = [
        f"{graph:<10} K={hops}"
        + (f", {options['attention_heads']} heads" if "attention_heads" in options else "")
        + (" + intents" if options.get("intent_round") else "")
        for graph, hops, options in families
    ]
    for name, (graph, hops, options) in zip(names, families):
        rate = train_throughput(graph, hops, "fp32", args.steps, store, model_options=options)
        print(f"  {name}: {rate:8,.0f}")
    print("\ntraining step on 8 joint states of 150 robots (17 neighbours each), median s:")
    for name, (graph, hops, options) in zip(names, families):
        seconds = crowd_step_seconds(graph, hops, max(3, args.steps // 4), options)
        print(f"  {name}: {seconds:6.2f}")
    print("\ndefault model (tokf_sage K=3), variants side by side:")
    base = None
    for variant in ("fp32", "channels_last", "bf16", "bf16+channels_last", "compile"):
        try:
            rate = train_throughput("tokf_sage", 3, variant, args.steps, store)
        except Exception as error:  # noqa: BLE001 - report and go on with the others
            print(f"  {variant:<18} failed: {type(error).__name__}: {error}")
            continue
        base = base or rate
        print(f"  {variant:<18} {rate:8,.0f}  ({rate / base:.2f}x)")
    batch_seconds = loader_seconds(store)
    step_seconds = BATCH * 10 / train_throughput("tokf_sage", 3, "fp32", args.steps, store)
    print(
        f"\nloader: {batch_seconds * 1000:.2f} ms per batch of {BATCH} steps = "
        f"{batch_seconds / (batch_seconds + step_seconds):.1%} of a training step"
    )
    print("\nrollout throughput (tokf_sage K=3, untrained, fixed 40 steps), agent-steps/s:")
    for agents, cases, size in ((10, 256, 20), (100, 16, 32)):
        rate = rollout_throughput(agents, cases, size, 40)
        print(f"  {agents:3d} agents x {cases:3d} cases on {size}x{size}: {rate:9,.0f}")
    print("\npeak RSS (fresh processes):")
    for part in ("train", "rollout"):
        output = subprocess.run(
            [
                sys.executable,
                "-m",
                "tokf.bench.train",
                "--child",
                part,
                "--threads",
                str(args.threads),
                "--steps",
                "5",
            ],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        figures = json.loads(output.strip().splitlines()[-1])
        label = (
            "training tokf_sage K=3 at batch 64"
            if part == "train"
            else "rollout 100 agents x 16 cases"
        )
        print(f"  {label}: {figures['peak_rss_mb']:.0f} MB")


if __name__ == "__main__":
    main()
