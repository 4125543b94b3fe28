"""The learned checkers' inference, three ways: numpy (what tampkit runs), torch, ONNX Runtime.

    python benchmarks/inference.py                   # the shipped NFC
    python benchmarks/inference.py --checkpoint my.safetensors --batches 1 6 64 256
    python benchmarks/inference.py --baseline ../main  # also another checkout of tampkit, as ratios

For each way: the time to make it ready in a fresh process that has already imported numpy and
tampkit's checker modules (the import of the framework and the model's loading: what a solve pays
for the checker), and the forward pass per action at several batch sizes, on images made by
tampkit's renderer from Unpack queries. Times are CPU seconds of the measuring process
(`time.process_time`, one thread everywhere), which load from other work on this 2-core machine does
not inflate as it does wall time.
onnxruntime and onnx are not tampkit dependencies: that row appears where they are installed
(`pip install onnxruntime onnx`). Also the checker's own steps per action: its image (view,
render and features, in the layout the checker asks for) and the whole checker (view, image,
forward pass, results) through `check_batch`, answers not cached. Each figure is a median of
repeats; one thread everywhere. Prints Markdown.

--baseline PATH measures the numpy rows (forward pass, image, whole checker) of the tampkit
checkout at PATH too, in the same sitting: this script runs in fresh processes with PYTHONPATH set to
each checkout in turn, alternating, so that both see the same load; the table gives both and their
ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

LOAD = {
    "numpy": ("from tampkit.feasibility.checkpoint import read_checkpoint\n"
              "from tampkit.feasibility.inference import NumpyNet\n"
              "d = read_checkpoint(PATH); NumpyNet(d.arch, d.tensors)\n"),
    "torch": ("import torch\ntorch.set_num_threads(1)\n"
              "from tampkit.feasibility.checkpoint import load_checkpoint\nload_checkpoint(PATH)\n"),
    "onnxruntime": ("import onnxruntime as ort\n"
                    "o = ort.SessionOptions(); o.intra_op_num_threads = 1; o.inter_op_num_threads = 1\n"
                    "ort.InferenceSession(ONNX, o, providers=['CPUExecutionProvider'])\n"),
}


PRELUDE = ("import time, numpy\nfrom tampkit.feasibility import checkpoint, inference, learned\n"
           "t0 = time.process_time()\n")


def _load_time(way: str, path: str, onnx: str, repeats: int) -> float:
    code = (PRELUDE + LOAD[way].replace("PATH", repr(path)).replace("ONNX", repr(onnx))
            + "print(time.process_time() - t0)\n")
    times = []
    for _ in range(repeats):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            raise RuntimeError(r.stderr[-500:])
        times.append(float(r.stdout.split()[-1]))
    return statistics.median(times)


def _per_action(fn, x, f, n: int, repeats: int) -> float:
    fn(x[:n], f[:n])
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn(x[:n], f[:n])
        times.append((time.process_time() - t0) / n * 1000)
    return statistics.median(times)


def _checker_rows(checker, queries, batches: list[int], repeats: int) -> dict[str, list[float]]:
    """The checker's image and whole query, ms per action at each batch size (answers not cached)."""
    from tampkit.feasibility import images

    arch = checker.ckpt.arch
    try:
        images.network_inputs(*images.stack_views([checker.view(queries[0])[:2]]), arch.image, checker.base,
                              arch.canonical, channels_last=False)
        layout = {"channels_last": False}      # what this checkout's checker asks for
    except TypeError:
        layout = {}                             # a checkout from before the planar images

    def image(qs):
        boxes, roles = images.stack_views([checker.view(q)[:2] for q in qs])
        images.network_inputs(boxes, roles, arch.image, checker.base, arch.canonical, **layout)

    def whole(qs):
        checker._answers.clear()
        checker.check_batch(qs)

    out = {}
    for name, fn in (("image", image), ("checker", whole)):
        out[name] = []
        for b in batches:
            fn(queries[:b])
            t = []
            for _ in range(repeats):
                t0 = time.process_time()
                fn(queries[:b])
                t.append((time.process_time() - t0) / b * 1000)
            out[name].append(statistics.median(t))
    return out


def _compare(args) -> None:
    """This checkout against args.baseline: the numpy rows, alternating fresh processes."""
    here = str(Path(__file__).resolve().parents[1])
    trees = {"this checkout": here, "baseline": str(Path(args.baseline).resolve())}
    runs: dict[str, list[dict]] = {k: [] for k in trees}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--json", "--checkpoint", str(Path(args.checkpoint).resolve()),
           "--repeats", str(args.repeats), "--batches", *map(str, args.batches)]
    for _ in range(args.rounds):
        for name, tree in trees.items():
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=tempfile.gettempdir(),
                               env={**os.environ, "PYTHONPATH": tree})
            if r.returncode != 0:
                raise RuntimeError(f"{name} ({tree}): {r.stderr[-800:]}")
            runs[name].append(json.loads(r.stdout.splitlines()[-1]))
    print(f"\nThis checkout ({here}) and the baseline ({trees['baseline']}), the same sitting: medians over "
          f"{args.rounds} alternating processes of medians of {args.repeats}; ms per action, CPU seconds, one thread\n")
    print("| row | checkout | " + " | ".join(f"batch {b}" for b in args.batches) + " |")
    print("|---" * (2 + len(args.batches)) + "|")
    for row in ("numpy forward", "image", "checker"):
        med = {k: [statistics.median(r[row][i] for r in runs[k]) for i in range(len(args.batches))] for k in trees}
        for k in trees:
            print(f"| {row} | {k} | " + " | ".join(f"{v:.4f}" for v in med[k]) + " |")
        print(f"| {row} | baseline / this | " + " | ".join(
            f"{a / b:.2f}x" for a, b in zip(med["baseline"], med["this checkout"])) + " |")


def main() -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    from learned import _queries

    from tampkit.domain_pack import shipped_domains_root
    from tampkit.feasibility import images
    from tampkit.feasibility.checkpoint import read_checkpoint
    from tampkit.feasibility.inference import NumpyNet
    from tampkit.feasibility.learned import SHIPPED, LearnedChecker, _blas_threads
    from tampkit.core.feasibility import CheckerContext
    from tampkit.world.scene import load_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", default=str(SHIPPED["nfc"]))
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 6, 64, 256])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--baseline", help="another tampkit checkout to measure against (see the docstring)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating processes per checkout (--baseline)")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)   # the numpy rows, for --baseline
    args = ap.parse_args()
    scene = load_scene(shipped_domains_root() / "unpack" / "scene.yaml")
    data = read_checkpoint(args.checkpoint)
    arch = data.arch
    n = max(args.batches)
    queries = _queries(scene, n, np.random.default_rng(0))
    checker = LearnedChecker("nfc" if arch.image.centre == "target" else "dvh",
                             CheckerContext(scene, {"checkpoint": args.checkpoint}, 0))
    views = [checker.view(q)[:2] for q in queries]
    boxes, roles = images.stack_views(views)
    x, f, _ = images.network_inputs(boxes, roles, arch.image, scene.robot.base_pose, arch.canonical)
    ways = {}
    net = NumpyNet(arch, data.tensors)
    try:      # the images the checker makes (planes where this checkout paints them so)
        xn = images.network_inputs(boxes, roles, arch.image, scene.robot.base_pose, arch.canonical,
                                   channels_last=False)[0]
    except TypeError:
        xn = x

    def numpy_fn(a, b):
        with _blas_threads(1):
            return net(xn[:len(a)], b)

    ways["numpy"] = numpy_fn
    if args.json:
        rows = _checker_rows(checker, queries, args.batches, args.repeats)
        rows["numpy forward"] = [_per_action(numpy_fn, x, f, b, args.repeats) for b in args.batches]
        print(json.dumps(rows))
        return
    onnx_path = ""
    try:
        import torch

        from tampkit.feasibility.checkpoint import load_checkpoint

        torch.set_num_threads(1)
        model = load_checkpoint(args.checkpoint).model.to(memory_format=torch.channels_last)

        def torch_fn(a, b):
            with torch.inference_mode():
                return model(torch.from_numpy(a), torch.from_numpy(b))

        ways["torch"] = torch_fn
        try:
            import onnxruntime as ort

            onnx_path = str(Path(tempfile.mkdtemp()) / "net.onnx")
            torch.onnx.export(model, (torch.zeros(2, 2, arch.image.pixels[1], arch.image.pixels[0]),
                                      torch.zeros(2, 3)), onnx_path, input_names=["image", "feature"],
                              output_names=["logits"], dynamo=False,
                              dynamic_axes={"image": {0: "n"}, "feature": {0: "n"}, "logits": {0: "n"}})
            o = ort.SessionOptions()
            o.intra_op_num_threads = o.inter_op_num_threads = 1
            sess = ort.InferenceSession(onnx_path, o, providers=["CPUExecutionProvider"])
            ways["onnxruntime"] = lambda a, b: sess.run(None, {"image": np.ascontiguousarray(a), "feature": b})
        except ImportError:
            pass
    except ImportError:
        pass
    print(f"{arch.name} ({arch.image.pixels[0]} x {arch.image.pixels[1]}), {Path(args.checkpoint).name}; medians of "
          f"{args.repeats}; one thread; CPU seconds\n")
    print("| way | ready in a fresh process (s) | " + " | ".join(f"forward, batch {b} (ms/action)" for b in args.batches)
          + " |")
    print("|---" * (2 + len(args.batches)) + "|")
    for name, fn in ways.items():
        load = _load_time(name, args.checkpoint, onnx_path, 3)
        cells = [f"{_per_action(fn, x, f, b, args.repeats):.4f}" for b in args.batches]
        print(f"| {name} | {load:.3f} | " + " | ".join(cells) + " |")
    rows = _checker_rows(checker, queries, args.batches, args.repeats)
    print("\nThe checker's steps, ms per action (answers not cached):\n")
    print("| step | " + " | ".join(f"batch {b}" for b in args.batches) + " |")
    print("|---" * (1 + len(args.batches)) + "|")
    print("| image (view, render, features) | " + " | ".join(f"{v:.4f}" for v in rows["image"]) + " |")
    print(f"| the whole `{checker.name}` checker | " + " | ".join(f"{v:.4f}" for v in rows["checker"]) + " |")
    if args.baseline:
        _compare(args)

if __name__ == "__main__":
    main()
