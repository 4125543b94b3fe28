"""The learned checkers' inference, three ways: numpy (what tampkit runs), torch, ONNX Runtime.

    python benchmarks/inference.py                   # the shipped NFC
    python benchmarks/inference.py --checkpoint my.safetensors --batches 1 6 64 256

For each way: the time to make it ready in a fresh process that has already imported numpy and
tampkit's checker modules (the import of the framework and the model's loading: what a solve pays
for the checker), and the forward pass per action at several batch sizes, on images made by
tampkit's renderer from Unpack queries. Times are CPU seconds of the measuring process
(`time.process_time`, one thread everywhere), which load from other work on this 2-core machine does
not inflate as it does wall time.
onnxruntime and onnx are not tampkit dependencies: that row appears where they are installed
(`pip install onnxruntime onnx`). Also the whole checker (view, image, forward pass) per action
through `check_batch`. Each figure is a median of repeats; one thread everywhere. Prints Markdown.
"""

from __future__ import annotations

import argparse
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

    def numpy_fn(a, b):
        with _blas_threads(1):
            return net(a, b)

    ways["numpy"] = numpy_fn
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
    whole = []
    for b in args.batches:
        checker._answers.clear()
        t = []
        for _ in range(args.repeats):
            checker._answers.clear()
            t0 = time.process_time()
            checker.check_batch(queries[:b])
            t.append((time.process_time() - t0) / b * 1000)
        whole.append(statistics.median(t))
    print("\nThe whole `nfc` checker (view, image, forward pass; answers not cached), ms per action: " +
          ", ".join(f"batch {b}: {w:.4f}" for b, w in zip(args.batches, whole)))


if __name__ == "__main__":
    main()
