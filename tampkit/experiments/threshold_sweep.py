"""threshold_sweep: the screen's threshold beta from 0.1 to 0.9, on held-out data and in solves.

    tampkit run +experiment=threshold_sweep                  # 9 betas; Unpack 0.02 m and 5 random scenes
    tampkit run +experiment=threshold_sweep quick=true       # 2 betas, a 40-scene dataset, Unpack 0.1 m

For each beta: the learned checker's accuracy, false feasible and false infeasible rates on a
held-out dataset (`dataset.*`, generated first when absent; classification.csv), and IDTMP-NFC's
plans refined, motion calls and total time on Unpack at `experiment.unpack_resolution` and on the
first `experiment.random_scenes` scenes of random_unpack's generator (results.csv, one row per
(beta, problem), plain IDTMP's rows beside as `plain`). summary.md has both tables and names the
beta with the least median total time; threshold.png plots them against beta.
"""

from __future__ import annotations

import csv
import io
import time
from pathlib import Path

from omegaconf import DictConfig

from tampkit import interrupts
from tampkit.config import plain
from tampkit.core.errors import InputError
from tampkit.experiments import RunContext
from tampkit.experiments.parts import my_share, part_of
from tampkit.experiments.report import median, read_results
from tampkit.io import pyplot, save_png
from tampkit.experiments.results import result_row, write_rows
from tampkit.io import read_json, write_atomic, write_json

PLAIN = "plain"


def _label(beta: float) -> str:
    return f"beta={beta:g}"


def _settings(cfg: DictConfig) -> dict:
    exp = plain(cfg.experiment)
    betas = exp.get("betas", [])
    scenes = exp.get("random_scenes", 0)
    resolution = exp.get("unpack_resolution", 0.02)
    if cfg.quick:
        q = exp.get("quick") or {}
        betas, scenes, resolution = q.get("betas", betas[:2]), q.get("random_scenes", 0), \
            q.get("unpack_resolution", resolution)
    if (not isinstance(betas, list) or not betas
            or not all(isinstance(b, (int, float)) and not isinstance(b, bool) and 0 < b < 1 for b in betas)):
        raise InputError(f"expected a list of thresholds between 0 and 1, got {betas!r}", source="experiment.betas")
    if isinstance(scenes, bool) or not isinstance(scenes, int) or scenes < 0:
        raise InputError(f"expected a whole number >= 0, got {scenes!r}", source="experiment.random_scenes")
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float)) or not resolution > 0:
        raise InputError(f"expected metres > 0, got {resolution!r}", source="experiment.unpack_resolution")
    checker = str(exp.get("checker", "nfc"))
    if checker not in ("nfc", "dvh"):
        raise InputError(f"expected nfc or dvh, got {checker!r}", source="experiment.checker")
    part, parts = part_of(exp)
    return {"betas": [float(b) for b in betas], "scenes": scenes, "resolution": float(resolution),
            "checker": checker, "scene_seed": int(exp.get("scene_seed", 0)), "part": part, "parts": parts,
            "generator": exp.get("generator"), "name": str(exp.get("name", "threshold_sweep")),
            "scene_resolution": float(exp.get("scene_resolution", 0.04))}


def run_threshold_sweep(ctx: RunContext) -> int:
    """Classify the held-out set at every beta, then solve every (beta, problem); write the report."""
    from rich.console import Console

    from tampkit.experiments.random_scenes import generate, ranges_from, write_pack
    from tampkit.experiments.sweep import _base_overrides, _resume_rows, solve_isolated
    from tampkit.from_config import load

    cfg, out = ctx.cfg, ctx.out_dir
    s = _settings(cfg)
    console = Console(stderr=True)
    if s["part"] == 0:
        _classify(ctx, s, console)
    base = [o for o in _base_overrides() if o.split("=")[0].lstrip("+~") not in ("domain", "resolution")]
    problems: list[tuple[str, list[str]]] = [("unpack", ["domain=unpack", f"resolution={s['resolution']}"])]
    ranges = ranges_from(s["generator"])
    for index in range(s["scenes"]):
        scene = generate(s["scene_seed"], index, ranges)
        if scene is None:
            continue
        pack = write_pack(scene, out / "scenes" / f"scene_{index:03d}")
        problems.append((pack.name, [f"domain={pack}", f"resolution={s['scene_resolution']}"]))
    variants = [(PLAIN, ["feasibility=motion"])] + [
        (_label(b), [f"feasibility={s['checker']}", f"checkers.{s['checker']}.beta={b}"]) for b in s["betas"]]
    runs = my_share([(v, ovs, p, povs) for v, ovs in variants for p, povs in problems], s["part"], s["parts"])
    results_path = out / "results.csv"
    rows = _resume_rows(results_path, s["name"], console, key=("variant", "problem"))
    done = {(str(r["variant"]), str(r["problem"])) for r in rows}
    (out / "plans").mkdir(exist_ok=True)
    loaded: dict[str, object] = {}
    for i, (variant, ovs, name, povs) in enumerate(runs, start=1):
        if (variant, name) in done:
            continue
        t0 = time.perf_counter()
        run_cfg = ctx.compose([*base, *povs, *ovs])
        if name not in loaded:
            loaded[name] = load(run_cfg, ctx.registry)
        result = solve_isolated(run_cfg, ctx.registry, loaded[name])
        if interrupts.requested():
            raise KeyboardInterrupt
        row = result_row(s["name"], variant, result)
        row["problem"], row["seed"], row["resolution"] = name, int(cfg.seed), float(run_cfg.resolution)
        write_json(out / "plans" / f"{name}_{variant}.json", result.document())
        rows.append(row)
        write_rows(results_path, rows)
        verdict = f"{len(result.steps)} actions" if result.solved else f"NOT SOLVED ({result.reason})"
        st = result.stats
        console.print(f"[{i}/{len(runs)}] {name} {variant:>9s}: {verdict}; plans refined {st.plans_refined}, motion "
                      f"calls {st.motion_calls}, total {st.total_time:.1f} s (wall {time.perf_counter() - t0:.1f} s)",
                      soft_wrap=True)
    for p in rebuild(out):
        console.print(f"wrote {p}", soft_wrap=True)
    return 0 if all(r["solved"] for r in rows) else 1


def _classify(ctx: RunContext, s: dict, console) -> None:
    """classification.json: the checker's rates at every beta on the held-out dataset (kept when made
    from the same dataset and checkpoint)."""
    from tampkit.experiments.learning import open_dataset
    from tampkit.feasibility.checkpoint import load_checkpoint
    from tampkit.feasibility.evaluation import predict, roc_auc, sweep
    from tampkit.feasibility.learned import checker_settings, resolve_checkpoint

    import numpy as np

    name = s["checker"]
    settings = checker_settings(name, (plain(ctx.cfg.checkers) or {}).get(name, {}))
    path = resolve_checkpoint(name, settings.checkpoint)
    data = open_dataset(ctx)
    target = ctx.out_dir / "classification.json"
    key = {"dataset_manifest_sha256": data.checksum(), "checkpoint": str(path), "betas": s["betas"]}
    if target.is_file():
        old = read_json(target, "classification record")
        if isinstance(old, dict) and all(old.get(k) == v for k, v in key.items()):
            return
    ckpt = load_checkpoint(path, key=f"checkers.{name}.checkpoint")
    probs = predict(ckpt.model, data, np.arange(len(data)), ckpt.arch)
    labels = data.arrays["feasible"]
    rows = [{"beta": r.pop("threshold"), **r} for r in sweep(probs, labels, s["betas"])]
    write_json(target, {**key, "dataset": str(data.path), "scenes": len(data),
                        "roc_auc": float(roc_auc(probs.ravel(), labels.ravel())), "rates": rows})
    console.print(f"classified {len(data)} held-out scenes x 5 directions at {len(rows)} thresholds", soft_wrap=True)


# --- the report --------------------------------------------------------------------------------

def _by(rows: list[dict]) -> tuple[list[str], dict[str, dict[str, list[dict]]]]:
    """Variants in beta order (plain first) and rows per variant, per problem group (unpack, random)."""
    variants = sorted({str(r["variant"]) for r in rows},
                      key=lambda v: -1.0 if v == PLAIN else float(v.partition("=")[2] or 0))
    out: dict[str, dict[str, list[dict]]] = {}
    for r in rows:
        group = "unpack" if str(r["problem"]) == "unpack" else "random"
        out.setdefault(str(r["variant"]), {}).setdefault(group, []).append(r)
    return variants, out


def summary_markdown(rows: list[dict], classification: dict | None, title: str) -> str:
    """Both tables (held-out rates; solves per beta) and the beta with the least median total time."""
    lines = [f"# {title}", ""]
    if classification:
        lines += [f"Held-out data: {classification['scenes']} scenes x 5 directions ({classification['dataset']}); "
                  f"checkpoint {classification['checkpoint']}; ROC AUC {classification['roc_auc']:.4f}.", "",
                  "| beta | accuracy | false feasible | false infeasible |", "|---|---|---|---|"]
        for r in classification["rates"]:
            lines.append(f"| {r['beta']:g} | {100 * r['accuracy']:.2f} % | {100 * r['false_feasible_rate']:.2f} % | "
                         f"{100 * r['false_infeasible_rate']:.2f} % |")
        lines.append("")
    variants, by = _by(rows)
    groups = [g for g in ("unpack", "random") if any(g in by[v] for v in variants)]
    res = {g: sorted({float(r["resolution"]) for v in variants for r in by[v].get(g, [])}) for g in groups}
    lines += ["Solves (random: medians over the random scenes; times in seconds on this machine):", "",
              "| variant | " + " | ".join(
                  f"{g} {'/'.join(f'{x:g}' for x in res[g])} m: solved, length, refined, motion calls, total s"
                  for g in groups) + " |",
              "|---|" + "---|" * len(groups)]
    best: dict[str, tuple[float, str]] = {}
    for v in variants:
        cells = [v]
        for g in groups:
            rs = by[v].get(g, [])
            ok = [r for r in rs if r["solved"]]
            t = median(rs, "total_time")
            if v != PLAIN and t is not None and len(ok) == len(rs) and (g not in best or t < best[g][0]):
                best[g] = (t, v)
            cells.append(f"{len(ok)}/{len(rs)}, {_fmt(median(ok, 'plan_length'), '{:.0f}')}, "
                         f"{_fmt(median(rs, 'plans_refined'), '{:.0f}')}, {_fmt(median(rs, 'motion_calls'), '{:.0f}')}, "
                         f"{_fmt(t, '{:.2f}')}")
        lines.append("| " + " | ".join(cells) + " |")
    if best:
        lines += ["", "Least median total time with every problem solved: " +
                  "; ".join(f"{g}: {v} ({t:.2f} s)" for g, (t, v) in best.items()) + "."]
    return "\n".join(lines) + "\n"


def _fmt(v: float | None, fmt: str) -> str:
    return fmt.format(v) if v is not None else "-"


def plot_threshold(rows: list[dict], classification: dict | None, path: Path, title: str) -> Path:
    """Held-out false feasible / false infeasible against beta, and plans refined and total time per beta."""
    fig, axes = pyplot().subplots(1, 3, figsize=(14, 4))
    if classification:
        b = [r["beta"] for r in classification["rates"]]
        axes[0].plot(b, [100 * r["false_feasible_rate"] for r in classification["rates"]], "o-", label="false feasible")
        axes[0].plot(b, [100 * r["false_infeasible_rate"] for r in classification["rates"]], "s-",
                     label="false infeasible")
        axes[0].plot(b, [100 * (1 - r["accuracy"]) for r in classification["rates"]], "^--", label="error")
        axes[0].legend(fontsize=8)
    axes[0].set_title("held-out data")
    axes[0].set_xlabel("beta")
    axes[0].set_ylabel("% of queries")
    variants, by = _by(rows)
    screened = [v for v in variants if v != PLAIN]
    xs = [float(v.partition("=")[2]) for v in screened]
    for ax, key, label in ((axes[1], "plans_refined", "plans refined (median)"),
                           (axes[2], "total_time", "total time, s (median)")):
        for g, style in (("unpack", "o-"), ("random", "s-")):
            ys = [median(by[v].get(g, []), key) for v in screened]
            if any(y is not None for y in ys):
                line, = ax.plot(xs, [float("nan") if y is None else y for y in ys], style, label=f"IDTMP-NFC, {g}")
                p = median(by.get(PLAIN, {}).get(g, []), key)
                if p is not None:
                    ax.axhline(p, color=line.get_color(), linestyle=":", label=f"plain IDTMP, {g}")
        ax.set_title(label)
        ax.set_xlabel("beta")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return save_png(fig, path)


def rebuild(run_dir: str | Path) -> list[Path]:
    """summary.md, threshold.png and classification.csv from run_dir's results.csv and classification.json."""
    run_dir = Path(run_dir)
    rows = read_results(run_dir)
    cls_path = next((p for p in [run_dir / "classification.json", *sorted(run_dir.glob("*/classification.json"))]
                     if p.is_file()), None)
    classification = read_json(cls_path, "classification record") if cls_path else None
    if classification is not None and not (isinstance(classification, dict) and isinstance(classification.get("rates"), list)):
        raise InputError("expected {rates: [...], ...}", source=str(cls_path))
    title = str(rows[0].get("experiment", "threshold_sweep"))
    written = [write_atomic(run_dir / "summary.md", summary_markdown(rows, classification, title)),
               plot_threshold(rows, classification, run_dir / "threshold.png", title)]
    if classification:
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(classification["rates"][0]))
        w.writeheader()
        w.writerows(classification["rates"])
        written.append(write_atomic(run_dir / "classification.csv", buf.getvalue()))
    return written
