"""Onboard benchmark: one robot's decision latency from the exported files, on one CPU core.

    python -m tokf.bench onboard [--calls 300] [--models tokf_sage_k3_ctg cnn_only_ctg ...]

Each model is exported with ``tokf-export``'s function (TorchScript and ONNX, each checked
equal to the PyTorch policy), then one robot's whole decision (encode its view, fuse every
round's incoming messages, decide) is timed with 0, 4 and 10 neighbours, for the TorchScript
file (``torch.jit.load``, 1 intra-op thread) and the ONNX file (ONNX Runtime, 1 thread).
Median over ``--calls`` calls; the goal is <= 1 ms. The messages' transmission is not in it.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import tempfile
import time

import torch

NEIGHBOURS = (0, 4, 10)


def _median_ms(function, calls: int) -> float:
    for _ in range(10):  # warm-up
        function()
    times = []
    for _ in range(calls):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return 1000 * statistics.median(times)


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m tokf.bench onboard", description=__doc__)
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument(
        "--models", nargs="+", default=["tokf_sage_k3_ctg", "sage_k3_ctg", "cnn_only_ctg", "gso_k3"]
    )
    args = parser.parse_args(argv)
    import onnxruntime

    from tokf.deploy import export_policy

    for noisy in ("onnx_ir", "onnxscript", "torch.onnx", "tokf.deploy"):
        logging.getLogger(noisy).setLevel(logging.WARNING)
    torch.set_num_threads(1)
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    print(f"one robot's decision, ms (median of {args.calls} calls, 1 thread)")
    formats = ("torchscript", "onnx")
    columns = "".join(f"{f'{fmt} M={m}':>18}" for fmt in formats for m in NEIGHBOURS)
    print(f"{'model':<18}{'rounds':>7}{columns}")
    with tempfile.TemporaryDirectory() as folder:
        for name in args.models:
            cards = {fmt: export_policy(name, fmt, folder) for fmt in ("torchscript", "onnx")}
            card = cards["onnx"]
            module = torch.jit.load(cards["torchscript"]["file"])
            session = onnxruntime.InferenceSession(
                cards["onnx"]["file"], options, providers=["CPUExecutionProvider"]
            )
            names = [i.name for i in session.get_inputs()]
            observation = torch.zeros(card["observation"]["shape"], dtype=torch.uint8)
            figures = []
            for file_format in ("torchscript", "onnx"):
                for count in NEIGHBOURS:
                    incoming = [torch.randn(count, dim) for dim in card["message_dims"]]
                    towards = torch.rand(count) < 0.5
                    if file_format == "torchscript":

                        def call(
                            module=module, observation=observation, incoming=incoming,
                            towards=towards,
                        ):
                            with torch.inference_mode():
                                module(observation, incoming, towards)

                    else:
                        values = {"observation": observation.numpy(), "towards": towards.numpy()}
                        values.update({f"incoming_{k}": m.numpy() for k, m in enumerate(incoming)})
                        feed = {key: values[key] for key in names}

                        def call(session=session, feed=feed):
                            session.run(None, feed)

                    figures.append(_median_ms(call, args.calls))
            cells = "".join(f"{ms:>18.3f}" for ms in figures)
            print(f"{name:<18}{card['rounds']:>7}{cells}")
