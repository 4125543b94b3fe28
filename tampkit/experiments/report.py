"""Reports: summary.md and figures rebuilt from a run directory's results.csv (`tampkit report DIR`)."""

from __future__ import annotations

import statistics
from pathlib import Path

from tampkit.core.errors import InputError
from tampkit.experiments.reference import AUTHORS_CODE_HERE, authors_here
from tampkit.io import pyplot, save_png, write_atomic

COLUMNS = [("solver_calls", "solver calls", "{:.1f}"), ("motion_calls", "motion calls", "{:.1f}"),
           ("plans_refined", "refined", "{:.1f}"), ("task_time", "task s", "{:.2f}"),
           ("motion_time", "motion s", "{:.2f}"), ("total_time", "total s", "{:.2f}")]


def median(rows: list[dict], key: str) -> float | None:
    """The median of a column over rows that have a value in it (None when none has)."""
    vals = [float(r[key]) for r in rows if r.get(key) not in ("", None)]
    return statistics.median(vals) if vals else None


def groups(rows: list[dict]) -> dict[tuple[str, float], list[dict]]:
    """Rows by (variant, resolution), resolutions coarse to fine."""
    out: dict[tuple[str, float], list[dict]] = {}
    for r in rows:
        out.setdefault((str(r["variant"]), float(r["resolution"] or 0)), []).append(r)
    return dict(sorted(out.items(), key=lambda kv: (kv[0][0], -kv[0][1])))


def summary_markdown(rows: list[dict], title: str) -> str:
    """The summary table: medians over solved runs per variant and resolution, beside the authors'."""
    lines = [f"# {title}", "",
             f"{len(rows)} runs, {sum(1 for r in rows if r['solved'])} solved. Medians over solved runs "
             "(all runs when none solved). Times in seconds on this machine.", ""]
    head = "| variant | step (m) | locations | solved | plan length | " + \
           " | ".join(c[1] for c in COLUMNS) + " |"
    lines += [head, "|" + "---|" * (5 + len(COLUMNS))]
    for (variant, res), rs in groups(rows).items():
        ok = [r for r in rs if r["solved"]] or rs
        cells = [variant, f"{res:g}", str(rs[0].get("locations", "")), f"{sum(1 for r in rs if r['solved'])}/{len(rs)}",
                 f"{median(ok, 'plan_length'):.0f}" if median(ok, "plan_length") is not None else "-"]
        for key, _, fmt in COLUMNS:
            m = median(ok, key)
            cells.append(fmt.format(m) if m is not None else "-")
        lines.append("| " + " | ".join(cells) + " |")
    resolutions = sorted({float(r["resolution"] or 0) for r in rows}, reverse=True)
    ref = [(res, authors_here(res)) for res in resolutions if authors_here(res)]
    if ref:
        lines += ["", "The authors' plain IDTMP (their code, this kind of machine; medians over successful "
                  "runs, from their public code; tampkit/experiments/reference.py):", "",
                  "| step (m) | locations | solver calls | MP calls | refined | task s | motion s | total s |",
                  "|---|---|---|---|---|---|---|---|"]
        for res, (locs, calls, task, motion, total, refined, mp) in ref:
            lines.append(f"| {res:g} | {locs} | {calls:g} | {mp:g} | {refined:g} | {task:g} | {motion:g} | {total:g} |")
        lines += ["", "Ratios (authors' median / ours, relevant generalisation where present):", "",
                  "| step (m) | solver calls | motion calls | total time |", "|---|---|---|---|"]
        g = groups(rows)
        for res, (locs, calls, task, motion, total, refined, mp) in ref:
            ours = g.get(("relevant", res)) or next((v for (var, r), v in g.items() if r == res), None)
            if not ours:
                continue
            ok = [r for r in ours if r["solved"]] or ours
            sc, mc, tt = (median(ok, k) for k in ("solver_calls", "motion_calls", "total_time"))
            lines.append(f"| {res:g} | {calls / sc:.1f}x | {mp / mc:.1f}x | {total / tt:.1f}x |"
                         if sc and mc and tt else f"| {res:g} | - | - | - |")
    pairs = sorted({v for v, _ in groups(rows)} & {v[4:] for v, _ in groups(rows) if v.startswith("nfc_")})
    if pairs:
        g = groups(rows)
        lines += ["", "IDTMP-NFC against plain IDTMP (medians; motion time ratio = plain / NFC):", "",
                  "| generalisation | step (m) | plans refined: plain / NFC | motion calls: plain / NFC | "
                  "motion s: plain / NFC | motion time ratio | total s: plain / NFC |", "|---|---|---|---|---|---|---|"]
        for base in pairs:
            for res in sorted({r for v, r in g if v == base}, reverse=True):
                a, b = g.get((base, res)), g.get((f"nfc_{base}", res))
                if not a or not b:
                    continue
                a = [r for r in a if r["solved"]] or a
                b = [r for r in b if r["solved"]] or b
                cells = []
                for key, fmt in (("plans_refined", "{:.0f}"), ("motion_calls", "{:.0f}"), ("motion_time", "{:.2f}")):
                    cells.append(f"{fmt.format(median(a, key))} / {fmt.format(median(b, key))}")
                ma, mb = median(a, "motion_time"), median(b, "motion_time")
                cells.append(f"{ma / mb:.1f}x" if mb else "-")
                cells.append(f"{median(a, 'total_time'):.2f} / {median(b, 'total_time'):.2f}")
                lines.append(f"| {base} | {res:g} | " + " | ".join(cells) + " |")
    unsolved = [r for r in rows if not r["solved"]]
    if unsolved:
        lines += ["", "Unsolved runs:", ""]
        for r in unsolved:
            lines.append(f"- {r['variant']} step {r['resolution']} seed {r['seed']}: {r['reason']}")
    return "\n".join(lines) + "\n"


def plot_sweep(rows: list[dict], path: Path, title: str) -> Path:
    """Task, motion and total time (median) against resolution, log scale, one line per variant."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    g = groups(rows)
    variants = sorted({v for v, _ in g})
    for ax, (key, label) in zip(axes, [("task_time", "task time"), ("motion_time", "motion time"),
                                       ("total_time", "total time")]):
        for v in variants:
            pts = sorted((res, median([r for r in rs if r["solved"]] or rs, key))
                         for (var, res), rs in g.items() if var == v)
            xs = [p[0] for p in pts if p[1] is not None]
            ys = [max(p[1], 1e-3) for p in pts if p[1] is not None]
            ax.plot(xs, ys, "o-", label=f"tampkit ({v})")
        col = {"task_time": 2, "motion_time": 3, "total_time": 4}[key]
        ref = sorted((res, row[col]) for res, row in AUTHORS_CODE_HERE.items())
        ax.plot([r[0] for r in ref], [r[1] for r in ref], "k--", alpha=0.6, label="authors' IDTMP (here)")
        ax.set_xlabel("discretisation step (m)")
        ax.set_title(label)
        ax.set_yscale("log")
        ax.invert_xaxis()
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("seconds (median)")
    axes[-1].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return save_png(fig, path)


def read_results(run_dir: Path, read_rows=None) -> list[dict]:
    """The rows of run_dir/results.csv (read by read_rows, default the solve experiments' reader);
    InputError when there is none or it has no rows."""
    if read_rows is None:
        from tampkit.experiments.results import read_rows

    results = run_dir / "results.csv"
    if not results.is_file():
        raise InputError("no results.csv here", source=str(run_dir))
    rows = read_rows(results)
    if not rows:
        raise InputError("results.csv has no rows", source=str(results))
    return rows


def rebuild(run_dir: str | Path) -> list[Path]:
    """Write summary.md (and sweep.png when several resolutions were run) from results.csv."""
    run_dir = Path(run_dir)
    results = run_dir / "results.csv"
    rows = read_results(run_dir)
    for i, r in enumerate(rows, start=2):
        for k in ("variant", "resolution", "seed", "solved"):
            if k not in r:
                raise InputError(f"missing column {k!r}", source=str(results), line=1)
        if not isinstance(r["solved"], bool):
            raise InputError(f"solved: expected True or False, got {r['solved']!r}", source=str(results), line=i)
        for k in ("resolution", "seed", *(c[0] for c in COLUMNS), "plan_length"):
            v = r.get(k, "")
            if v not in ("", None) and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise InputError(f"{k}: expected a number, got {v!r}", source=str(results), line=i)
    title = str(rows[0].get("experiment", "results"))
    written = [write_atomic(run_dir / "summary.md", summary_markdown(rows, title))]
    if len({r["resolution"] for r in rows}) > 1:
        written.append(plot_sweep(rows, run_dir / "sweep.png", title))
    return written


def rebuild_run(run_dir: str | Path, registry) -> list[Path]:
    """What `tampkit report DIR` does: merge a split run's parts when DIR holds them, then rebuild
    summary.md and the figures with the report of the experiment that made the results."""
    from tampkit.experiments.parts import merge_parts, part_folders

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError("no such folder", source=str(run_dir))
    written: list[Path] = []
    # a split run's folder: its parts' results are merged into it (again, after a part has grown)
    whole = not (run_dir / "results.csv").is_file() or "parts" in _settings_doc(run_dir)
    if whole and part_folders(run_dir):
        written.append(merge_parts(run_dir))
    runner = _settings_doc(run_dir).get("settings", {}).get("experiment.runner")
    entry = registry.experiments.get(str(runner)) if runner else None
    report = getattr(entry.spec, "report", None) if entry is not None else None
    return written + list((report or rebuild)(run_dir))


def _settings_doc(run_dir: Path) -> dict:
    from tampkit.experiments import settings as run_settings
    from tampkit.io import read_json

    path = run_dir / run_settings.SETTINGS_FILE
    if not path.is_file():
        return {}
    doc = read_json(path, "settings record")
    return doc if isinstance(doc, dict) else {}
