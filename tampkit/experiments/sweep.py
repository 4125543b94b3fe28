"""Sweeps: solve a domain over resolutions x seeds x variants, one row per run in results.csv.

Configured by conf/experiment/*.yaml (e.g. unpack_sweep.yaml):

    experiment:
      name: unpack_sweep          # the title of summary.md
      runner: sweep
      resolutions: [0.10, 0.08]
      seeds: [0, 1, 2]
      variants:                   # label -> overrides applied on top of the command line's
        relevant: [generalisation=relevant]
        state: [generalisation=state]
      quick: {resolutions: [0.1], seeds: [0]}   # what quick=true keeps

The runs go cell by cell: for each resolution and seed, every variant in turn (in a split run,
`experiment.parts` jobs, each takes every parts-th of that order). Every run is composed anew from
the command line's overrides plus the variant's, so a variant may
change anything (feasibility=nfc, strategy.reuse_prefixes=false, ...). results.csv is rewritten
atomically after every run; running the same command with hydra.run.dir=DIR resumes, skipping
the runs DIR/results.csv already holds (rows that are no complete result are dropped and run again;
other settings than the rows were made with are refused: tampkit/experiments/settings.py). An
interrupted run (Ctrl-C, SIGTERM) writes no row: the interrupt ends the sweep, exit status 130.
"""

from __future__ import annotations

import gc
import sys
import time

from omegaconf import DictConfig

from tampkit import interrupts
from tampkit.tamp.settings import plain
from tampkit.core.errors import InputError
from tampkit.experiments import RunContext
from tampkit.experiments.parts import my_share, part_of
from tampkit.experiments.results import load_results, result_row, write_rows
from tampkit.io import write_json
from tampkit.core.limits import Deadline, LimitReached, TimeLimitOverrun, solving
from tampkit.core.plan import SolveResult

def _base_overrides() -> list[str]:
    from hydra.core.hydra_config import HydraConfig

    try:
        task = list(HydraConfig.get().overrides.task)
    except ValueError:
        return []
    # The experiment itself and its reduced form are part of the base; the sweep sets these.
    return [o for o in task if not o.split("=")[0].lstrip("+~") in ("resolution", "seed")]


def _grid(cfg: DictConfig) -> tuple[list[float], list[int], dict[str, list[str]]]:
    exp = plain(cfg.experiment)
    resolutions = exp.get("resolutions", [cfg.resolution])
    seeds = exp.get("seeds", [cfg.seed])
    variants = exp.get("variants") or {"default": []}
    if cfg.quick:
        q = exp.get("quick") or {}
        resolutions = q.get("resolutions", resolutions[:1])
        seeds = q.get("seeds", seeds[:1])
        variants = quick_variants(variants, q.get("variants"))
    check_variants(variants, "[generalisation=state]")
    return [float(r) for r in resolutions], [int(s) for s in seeds], variants


def quick_variants(variants: dict[str, list[str]], chosen: list[str] | None) -> dict[str, list[str]]:
    """The variants experiment.quick.variants keeps (all when it names none); InputError for an unknown one."""
    if chosen is None:
        return variants
    unknown = [v for v in chosen if v not in variants]
    if unknown:
        raise InputError(f"unknown variant(s) {unknown} (variants: {', '.join(variants)})",
                         source="experiment.quick.variants")
    return {k: variants[k] for k in chosen}


def check_variants(variants: dict, example: str) -> None:
    """InputError naming experiment.variants.LABEL unless every variant is a list of override strings."""
    for label, ovs in variants.items():
        if not isinstance(ovs, list) or not all(isinstance(o, str) for o in ovs):
            raise InputError(f"expected a list of overrides like {example}", source=f"experiment.variants.{label}")


def run_sweep(ctx: RunContext) -> int:
    """Run every (variant, resolution, seed), append rows, then write summary.md and figures."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from tampkit.experiments.report import rebuild
    from tampkit.from_config import load

    cfg, out = ctx.cfg, ctx.out_dir
    name = str(cfg.experiment.get("name", "sweep"))
    resolutions, seeds, variants = _grid(cfg)
    base = _base_overrides()
    results_path = out / "results.csv"
    console = Console(stderr=True)
    rows = _resume_rows(results_path, name, console)
    done = {(r["variant"], float(r["resolution"]), int(r["seed"])) for r in rows}
    # cell by cell, every variant of a (resolution, seed) in turn: the load of a busy machine, which
    # drifts over minutes, then falls alike on the variants a summary compares
    runs = my_share([(v, r, s) for r in resolutions for s in seeds for v in variants],
                    *part_of(plain(cfg.experiment)))
    todo = [x for x in runs if (x[0], x[1], x[2]) not in done]
    if rows:
        console.print(f"resuming {name}: skipping {len(runs) - len(todo)} of {len(runs)} runs already in "
                      f"{results_path}", soft_wrap=True)
    problems: dict[tuple, object] = {}
    warmed: set[tuple] = set()
    (out / "plans").mkdir(exist_ok=True)
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console, transient=False) as progress:
        bar = progress.add_task(name, total=len(runs), completed=len(runs) - len(todo))
        for i, (variant, res, seed) in enumerate(todo, start=len(runs) - len(todo) + 1):
            run_cfg = ctx.compose([*base, *variants[variant], f"resolution={res}", f"seed={seed}"])
            progress.update(bar, description=f"{name}: {variant} r={res:g} seed={seed}")
            key = (str(run_cfg.domain.name), run_cfg.domain.file, run_cfg.domain.problem,
                   run_cfg.domain.scene, res)
            if key not in problems:
                try:
                    problems[key] = load(run_cfg, ctx.registry)
                except (LimitReached, TimeLimitOverrun):
                    # too big or too slow to load within the limits: each run loads it for itself,
                    # within its own limits, and its row says why it has no plan
                    problems[key] = None
            if problems[key] is not None:
                _warm(run_cfg, ctx.registry, problems[key], warmed)
            t0 = time.perf_counter()
            result = solve_isolated(run_cfg, ctx.registry, problems[key])
            if interrupts.requested():
                raise KeyboardInterrupt      # arrived, but swallowed on the way: still no row for this run
            row = result_row(name, variant, result)
            # the run's place in the grid, also where the problem has no use for it (a domain
            # without a scene has no resolution), so that a resume finds it
            row["resolution"], row["seed"] = res, seed
            # the plan document first: a row is the record that the run is done, so it may not
            # exist without the document (a full disk between the two would leave such a row)
            write_json(out / "plans" / f"{variant}_r{res:g}_s{seed}.json", result.document())
            rows.append(row)
            write_rows(results_path, rows)
            s = result.stats
            verdict = f"{len(result.steps)} actions" if result.solved else f"NOT SOLVED ({result.reason})"
            progress.console.print(
                f"[{i}/{len(runs)}] {variant:>10s} r={res:<5g} seed={seed}: {verdict}; solver calls {s.solver_calls}, "
                f"motion calls {s.motion_calls}, plans refined {s.plans_refined}, "
                f"task {s.task_time:.1f} s, motion {s.motion_time:.1f} s, total {s.total_time:.1f} s "
                f"(wall {time.perf_counter() - t0:.1f} s)", soft_wrap=True)
            progress.advance(bar)
    for p in rebuild(out):
        console.print(f"wrote {p}", soft_wrap=True)
    return 0 if all(r["solved"] for r in rows) else 1


def _resume_rows(path, name: str, console, key: tuple[str, ...] = ("variant", "resolution", "seed")) -> list[dict]:
    """The complete results of path to keep; rows that are none (interrupted, unparsable, another
    experiment's, a repeat by the columns in key) are dropped with a note and, being missing, run again."""
    loaded = load_results(path)
    rows, dropped, seen = [], list(loaded.rejected), {}
    columns = key
    for line, r in zip(loaded.lines, loaded.rows):
        key = tuple(str(r.get(c, "")) if c in ("variant", "problem") else r.get(c) for c in columns)
        if isinstance(r["resolution"], bool) or not isinstance(r["resolution"], (int, float)):
            dropped.append((line, f"resolution: expected a number, got {r['resolution']!r}"))
        elif str(r["experiment"]) != name:
            dropped.append((line, f"a row of experiment {r['experiment']!r}, not {name!r}"))
        elif key in seen:
            dropped.append((line, f"a repeat of line {seen[key]}"))
        else:
            seen[key] = line
            rows.append(r)
    if dropped:
        dropped.sort()
        shown = "; ".join(f"line {line}: {why}" for line, why in dropped[:5])
        more = f"; and {len(dropped) - 5} more" if len(dropped) > 5 else ""
        console.print(f"note: {path}: dropping {len(dropped)} row(s) that are not a complete result, to run "
                      f"again ({shown}{more})", soft_wrap=True)
        write_rows(path, rows)
    return rows


def _warm(cfg: DictConfig, registry, problem, warmed: set) -> None:
    """Build each distinct feasibility pipeline once in this process before its first run.

    Runs are forked from this process (solve_isolated), so what a checker imports or loads the first
    time (torch and a network, for the learned ones) is then shared by every run instead of being
    charged to each.
    """
    from tampkit.tamp.pipeline import build_pipeline

    names = tuple(plain(cfg.feasibility.pipeline))
    if problem.scene is None or names in warmed:
        return
    warmed.add(names)
    try:
        with solving(Deadline(float(cfg.time_limit))):   # a huge scene: the runs meet the limit themselves
            pipeline, _ = build_pipeline(list(names), registry, problem.scene, plain(cfg.checkers) or {},
                                         int(cfg.seed))
    except (LimitReached, TimeLimitOverrun):
        return
    pipeline.close()


def solve_isolated(cfg: DictConfig, registry, problem) -> SolveResult:
    """One run of a sweep in a forked child process, so that every run starts from the same state.

    In one long-lived process, a run's speed depends on the runs before it (z3 and Python heaps
    grow, the collector traverses what earlier runs left): in a 60-run sweep the same solve took up
    to 2.5 times as long late as alone. A forked child shares the loaded problem copy-on-write, so
    isolation costs milliseconds. Where fork does not exist, the run happens in this process.
    """
    from tampkit.forked import can_fork, run_forked
    from tampkit.from_config import solve

    if not can_fork():
        return solve(cfg, registry, problem=problem)
    from tampkit.feasibility.learned import keep_blas_single_threaded

    # a run that inherits one BLAS thread never resets its BLAS, which would cost it a spinning
    # thread on the other core (the learned checkers' _blas_threads)
    keep_blas_single_threaded()
    gc.collect()
    return run_forked(lambda: solve(cfg, registry, problem=problem), what="a sweep run")


def run_single(ctx: RunContext) -> int:
    """`tampkit run` without an experiment: solve the configured problem once."""
    from tampkit.experiments.report import rebuild
    from tampkit.from_config import solve

    out = ctx.out_dir
    result = solve(ctx.cfg, ctx.registry)
    print(result.text())
    write_json(out / "plan.json", result.document())
    write_rows(out / "results.csv", [result_row("solve", "default", result)])
    for p in rebuild(out):
        print(f"wrote {p}", file=sys.stderr)
    return 0 if result.solved else 1
