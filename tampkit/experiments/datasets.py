"""The make_dataset experiment: generate (or resume) a feasibility dataset, then summarise its label mix.

    tampkit run +experiment=make_dataset dataset.size=20000 dataset.seed=1 dataset.path=data/ds1
    tampkit run -m +experiment=make_dataset dataset.path=/shared/ds dataset.size=240000 \\
        dataset.parts=48 'dataset.part=range(48)' hydra/launcher=submitit_slurm     # one job per part

Writes into the run directory: config.yaml, summary.md (the dataset's info beside the paper's label
rates) and label_mix.png; the dataset itself goes to dataset.path (default: dataset/ in the run
directory). quick=true makes 40 scenes.
"""

from __future__ import annotations

import time
from pathlib import Path

from tampkit.tamp.settings import plain
from tampkit.experiments import RunContext
from tampkit.io import write_atomic

QUICK_SIZE = 40


def dataset_path(ctx: RunContext) -> Path:
    """Where the dataset of these settings lives: dataset.path, or dataset/ in the run directory."""
    p = ctx.cfg.dataset.path
    return Path(str(p)) if p else ctx.out_dir / "dataset"


def make_dataset(ctx: RunContext, path: Path | None = None) -> dict | None:
    """Generate the dataset the settings describe (resuming), with a progress bar; its manifest, or None."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from tampkit.feasibility.generate import claim, generate, plan_from_settings

    cfg = ctx.cfg
    settings = plain(cfg.dataset)
    if cfg.quick:
        settings["size"] = min(settings["size"], QUICK_SIZE)
    plan = plan_from_settings(settings, (plain(cfg.checkers) or {}).get("motion", {}))
    path = path or dataset_path(ctx)
    claim(path, plan, write=False)    # a folder made with other settings is refused before any work
    console = Console(stderr=True)
    part, parts = int(settings["part"]), int(settings["parts"])
    job = f" (part {part} of {parts})" if parts > 1 else ""
    console.print(f"dataset {path}: {plan.size} scenes, seed {plan.seed}, {plan.shard_count} shards{job}")
    t0 = time.perf_counter()
    with Progress(TextColumn("[bold]labelling scenes"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[rate]}"), TimeRemainingColumn(), console=console) as bar:
        task = bar.add_task("scenes", total=None, rate="")
        start = [None]
        last_line = [t0]

        def progress(done: int, total: int) -> None:
            if start[0] is None:
                start[0] = done
            dt = time.perf_counter() - t0
            rate = f"{(done - start[0]) / dt:.1f} scenes/s" if dt > 1 and done > start[0] else ""
            bar.update(task, completed=done, total=total, rate=rate)
            # logs (a cluster job, a redirected run) get a plain line every minute instead of a live bar
            if not console.is_terminal and (time.perf_counter() - last_line[0] > 60 or done == total):
                last_line[0] = time.perf_counter()
                console.print(f"labelled {done} of {total} scenes ({rate or 'starting'})")

        manifest = generate(plan, path, workers=int(settings["workers"]), part=part, parts=parts,
                            progress=progress, note=lambda text: console.print(f"note: {text}", markup=False,
                                                                                highlight=False))
    dt = time.perf_counter() - t0
    if manifest is None:
        console.print(f"part {part} of {parts} done in {dt:.0f} s; the manifest is written by the job that "
                      "finds every shard present (run any part again to finish)")
    else:
        console.print(f"{path}: {manifest['size']} scenes ready ({dt:.0f} s for this command)")
    return manifest


def run_make_dataset(ctx: RunContext) -> int:
    """The experiment: make the dataset, then write summary.md and label_mix.png into the run directory."""
    from tampkit.feasibility.dataset import info_text
    from tampkit.feasibility.plots import label_mix_figure

    path = dataset_path(ctx)
    manifest = make_dataset(ctx, path)
    if manifest is None:
        return 0
    text = info_text(path)
    print(text)
    write_atomic(ctx.out_dir / "summary.md", f"# make_dataset\n\n```\n{text}\n```\n\n![label mix](label_mix.png)\n")
    label_mix_figure(manifest, ctx.out_dir / "label_mix.png")
    return 0
