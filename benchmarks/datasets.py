"""Feasibility-data benchmark: labelled scenes per second, ms per image for both renderers, bytes per sample.

    python benchmarks/datasets.py                       # 400 scenes per generation run
    python benchmarks/datasets.py --scenes 2000 --command 20000   # also time the whole make_dataset command

Prints markdown tables (docs/datasets.md has a measured copy). Generation runs make fresh datasets in
a temporary folder with 1 and 2 worker processes (the whole generate() call, pool start-up included);
--command N also times `tampkit run +experiment=make_dataset dataset.size=N` end to end in a subprocess.
Figures on a 2-core machine are noisy: compare ratios within one run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from tampkit import config
from tampkit.feasibility import dataset as ds
from tampkit.feasibility import images
from tampkit.feasibility.generate import generate, plan_from_settings
from tampkit.feasibility.sampler import check_sampler, robot_setup, sample_scene, scene_arrays
from tampkit.plugins.manager import registry


def _settings(overrides):
    cfg = config.compose(["+experiment=make_dataset", *overrides], registry())   # dataset.*: an experiment's
    return config.plain(cfg.dataset), (config.plain(cfg.checkers) or {}).get("motion", {})


def generation(scenes: int, workers: int, tmp: Path) -> tuple[float, dict]:
    d, m = _settings([f"dataset.size={scenes}", f"dataset.shard_size={max(1, scenes // 8)}", "dataset.seed=123"])
    t = time.perf_counter()
    manifest = generate(plan_from_settings(d, m), tmp / f"gen{workers}", workers=workers)
    return scenes / (time.perf_counter() - t), manifest


def command(scenes: int, tmp: Path) -> float:
    out = tmp / "command"
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "tampkit", "run", "+experiment=make_dataset", f"dataset.size={scenes}",
                    "dataset.seed=321", f"dataset.path={out / 'ds'}", f"hydra.run.dir={out / 'run'}"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return scenes / (time.perf_counter() - t)


def per_image(fn, repeat: int) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t) / repeat * 1000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=400, help="scenes per generation run")
    ap.add_argument("--command", type=int, default=0, help="also time the whole make_dataset command at this size")
    ap.add_argument("--batch", type=int, default=64)
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}; scenes per generation run: {args.scenes}\n")
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        rates = {w: generation(args.scenes, w, tmp) for w in (1, 2)}
        print("| generation | labelled scenes / s (5 directions each) |")
        print("|---|---|")
        for w, (rate, _) in rates.items():
            print(f"| generate(), {w} worker{'s' if w > 1 else ''} | {rate:.1f} |")
        if args.command:
            print(f"| `tampkit run +experiment=make_dataset dataset.size={args.command}` (whole command, "
                  f"default workers) | {command(args.command, tmp):.1f} |")
        manifest = rates[2][1]
        folder = tmp / "gen2"
        disk = sum((folder / s["file"]).stat().st_size for s in manifest["shards"])
        data = ds.FeasibilityDataset.open(folder)
        print()
        print("| storage | bytes per sample |")
        print("|---|---|")
        print(f"| on disk (compressed shards) | {disk / manifest['size']:.0f} |")
        print(f"| in memory (arrays; images rendered on demand) | {data.nbytes / len(data):.0f} |")
        print(f"| RAM per 10k samples | {data.nbytes / len(data) * 1e4 / 1e9:.4f} GB |")

    d, _ = _settings([])
    s, setup = check_sampler(d["sampler"]), robot_setup(d["robot"])
    rng = np.random.default_rng(0)
    views = [scene_arrays(sample_scene(rng, s, setup)) for _ in range(args.batch)]
    boxes = np.stack([v[0] for v in views])
    roles = np.stack([v[1] for v in views])
    print()
    print(f"| image | pixels | analytic, single (ms) | analytic, batch of {args.batch} (ms per image) | "
          "pybullet camera, single (ms) | camera / analytic single |")
    print("|---|---|---|---|---|---|")
    with images.BulletRenderer() as cam:
        for spec in (images.OBJECT_IMAGE, images.DESK_IMAGE, images.WIDE_DESK_IMAGE):
            single = np.mean([per_image(lambda b=b, r=r: images.render(b, r, spec), 20) for b, r in views[:8]])
            batch = per_image(lambda: images.render(boxes, roles, spec), 5) / args.batch
            camera = np.mean([per_image(lambda b=b, r=r: cam.render(b, r, spec), 3) for b, r in views[:8]])
            print(f"| {spec.name} ({spec.size[0]} x {spec.size[1]} m) | {spec.pixels[0]} x {spec.pixels[1]} | "
                  f"{single:.3f} | {batch:.4f} | {camera:.2f} | {camera / single:.0f}x |")


if __name__ == "__main__":
    main()
