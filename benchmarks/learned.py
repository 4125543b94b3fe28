"""The paper's Table I for tampkit's learned checkers: NFC and both DVH sizes in one run.

    python benchmarks/learned.py --dataset data/train          # train epochs on (up to) 10,000 of its scenes
    python benchmarks/learned.py                               # makes a 2,000-scene dataset first

Per network: parameters; query time per action (view + image + forward pass, through the checker
plugin), single and batched; training time per 10k samples per epoch (one epoch, batch 32, rendering
included); RAM per 10k samples (what training holds: the dataset's rows, plus one batch of images),
beside what the same samples would take stored as 8-bit images (the paper's measure). Prints markdown
tables; docs/learned.md has a measured copy. Compare ratios within one run: this is a noisy 2-core VM.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

PAPER = {"nfc": (28601, 0.038, 3.0, 0.19), "dvh": (42201, 0.045, 5.2, 0.36), "dvh_wide": (134201, 0.092, 22.5, 1.43),
         "nfc (shipped)": (28601, 0.038, 3.0, 0.19)}


def _dataset(path: str | None, tmp: Path):
    from tampkit import config
    from tampkit.feasibility.dataset import FeasibilityDataset
    from tampkit.feasibility.generate import generate, plan_from_settings
    from tampkit.plugins.manager import registry

    if path:
        return FeasibilityDataset.open(path)
    cfg = config.compose(["+experiment=make_dataset", "dataset.size=2000", "dataset.seed=77"], registry())
    generate(plan_from_settings(config.plain(cfg.dataset), {}), tmp / "ds")
    return FeasibilityDataset.open(tmp / "ds")


def _queries(scene, n: int, rng):
    """n distinct pick and place queries: Unpack's boxes at random grid locations of its regions."""
    from tampkit.core.feasibility import FeasibilityQuery, WorldState
    from tampkit.world.scene import discretise

    disc = discretise(scene, 0.02)
    locs = list(disc.locations)
    out = []
    for k in range(n):
        at = dict(zip(("green", "blue", "red"), rng.choice(len(locs), 3, replace=False)))
        poses = {b: disc.placed_pose(scene, b, locs[i], (0, 0, 0, 1)) for b, i in at.items()}
        body = ("green", "blue", "red")[k % 3]
        loc = locs[at[body]]
        where = {"location": loc, "region": disc.locations[loc].region}
        if k % 2 == 0:
            st = WorldState(poses, scene.robot.initial_configuration)
            out.append(FeasibilityQuery("pick", body, "+z", poses[body], st, **where))
        else:
            st = WorldState({b: p for b, p in poses.items() if b != body}, scene.robot.initial_configuration,
                            body, None, scene.body(body).pose)
            out.append(FeasibilityQuery("place", body, "+z", poses[body], st, **where))
    return out


def main() -> None:
    import torch

    from tampkit.domain_pack import shipped_domains_root
    from tampkit.experiments.learning import _card_data
    from tampkit.feasibility import learned
    from tampkit.feasibility.checkpoint import write_checkpoint
    from tampkit.feasibility.models import ARCHITECTURES, FeasibilityNet, parameter_count
    from tampkit.core.feasibility import CheckerContext
    from tampkit.feasibility.training import batch_inputs, train
    from tampkit.world.scene import load_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", help="a dataset folder (default: make a 2,000-scene one)")
    ap.add_argument("--batch", type=int, default=256, help="queries per batched call")
    ap.add_argument("--train-scenes", type=int, default=10000)
    args = ap.parse_args()
    torch.set_num_threads(2)
    scene = load_scene(shipped_domains_root() / "unpack" / "scene.yaml")
    rng = np.random.default_rng(0)
    queries = _queries(scene, args.batch, rng)
    rows = []
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        data = _dataset(args.dataset, tmp)
        sub = data
        if len(data) > args.train_scenes:
            from tampkit.feasibility.dataset import FeasibilityDataset

            keep = np.arange(args.train_scenes)
            sub = FeasibilityDataset(data.path, data.manifest, {k: v[keep] for k, v in data.arrays.items()})
        from tampkit.feasibility.checkpoint import load_checkpoint
        from tampkit.feasibility.learned import SHIPPED

        shipped = load_checkpoint(SHIPPED["nfc"])
        nets = [(name, arch, FeasibilityNet(arch)) for name, arch in ARCHITECTURES.items()]
        nets.append(("nfc (shipped)", shipped.arch, shipped.model))
        for name, arch, net in nets:
            ckpt = tmp / f"{name.split()[0]}{len(rows)}.safetensors"
            write_checkpoint(ckpt, net, _card_data(data))
            kind = "nfc" if arch.image.centre == "target" else "dvh"
            checker = learned.LearnedChecker(kind, CheckerContext(scene, {"checkpoint": str(ckpt), "threads": 2}, 0))
            checker.check_batch(queries[:8])
            t0 = time.perf_counter()
            for q in queries[:64]:
                checker.check(q)
            single = (time.perf_counter() - t0) / 64 * 1000
            reps = 5
            t0 = time.perf_counter()
            for _ in range(reps):
                checker.check_batch(queries)
            batched = (time.perf_counter() - t0) / reps / len(queries) * 1000
            t0 = time.perf_counter()
            for _ in range(reps):
                checker.check_batch(queries[:6])
            plan = (time.perf_counter() - t0) / reps / 6 * 1000
            result = train(sub, arch, {"epochs": 1, "batch_size": 32, "split": 0.9, "seed": 0,
                                       "augment": "symmetry" if "shipped" in name else "none", "threads": 2})
            per10k = result.seconds_per_10k_per_epoch
            x = batch_inputs(sub, np.arange(32), arch)
            batch_bytes = x.image.numel() * 4 + x.feature.numel() * 4
            ram = (sub.nbytes / len(sub) * 1e4 + batch_bytes) / 1e9
            stored = 2 * arch.image.pixels[0] * arch.image.pixels[1] * 1e4 / 1e9
            rows.append((name, arch, parameter_count(net), single, plan, batched, per10k, ram, stored))
    print(f"cores: {os.cpu_count()}; batched: {args.batch} queries per call; training on {len(sub)} scenes "
          f"({int(round(0.9 * len(sub)))} trained)\n")
    print("| network | image | parameters (paper) | query ms/action: single | plan of 6 | batch of "
          f"{args.batch} (paper) | training s per 10k per epoch (paper) | RAM GB per 10k: rows + a batch | "
          "as 8-bit images (paper) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, arch, params, single, plan, batched, per10k, ram, stored in rows:
        p = PAPER[name]
        print(f"| {name} | {arch.image.pixels[0]} x {arch.image.pixels[1]} | {params:,} ({p[0]:,}) | {single:.3f} | "
              f"{plan:.3f} | {batched:.4f} ({p[1]}) | {per10k:.2f} ({p[2]}) | {ram:.4f} | {stored:.2f} ({p[3]}) |")


if __name__ == "__main__":
    main()
