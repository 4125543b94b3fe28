"""random_unpack: IDTMP and IDTMP-NFC on random Unpack scenes, as in the paper's Fig. 6.

    tampkit run +experiment=random_unpack                      # 100 scenes of seed 0 at 0.04 m
    tampkit run +experiment=random_unpack experiment.scenes=20 experiment.scene_seed=7
    tampkit run +experiment=random_unpack quick=true           # 2 scenes, 2 variants (smoke tests)

Scene i of `experiment.scene_seed` (tampkit/experiments/random_scenes.py) is written as a pack in
scenes/scene_NNN/ and first solved by the keep variant (plain IDTMP, `experiment.keep.variant`)
within `experiment.keep.time_limit` seconds: a scene it does not solve, or that is no valid scene
(a table in the robot's way), is rejected, counted and not run further, as the paper kept only
scenes the original IDTMP solves. Every kept scene is then solved by every other variant. One
row per (scene, variant) in results.csv (`problem` is the scene's name), written atomically after
every run; the same command with hydra.run.dir=DIR resumes. summary.md sets the medians per variant
beside the paper's figures; scenes.png shows a sample of the scenes, distributions.png the per-scene
plans refined, motion time and total time of each variant.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from omegaconf import DictConfig

from tampkit import interrupts
from tampkit.config import plain
from tampkit.core.errors import InputError, TampkitError
from tampkit.experiments import RunContext
from tampkit.experiments.parts import my_share, part_of
from tampkit.experiments.random_scenes import generate, ranges_from, write_pack
from tampkit.experiments.report import median, read_results
from tampkit.io import pyplot, save_png
from tampkit.experiments.sweep import check_variants, quick_variants
from tampkit.experiments.results import result_row, write_rows
from tampkit.io import write_atomic, write_json

# The paper's figures for 100 random Unpack scenes (its Sec. V-B).
PAPER = {"refined_plain": 26, "refined_nfc": 2, "motion_time_saved": 63.5, "solved_nfc": 92.0}
REJECTED = "rejected"          # the reason's start on a keep run's row whose scene is not kept


def _settings(cfg: DictConfig) -> dict:
    exp = plain(cfg.experiment)
    variants = exp.get("variants") or {}
    if not isinstance(variants, dict) or not variants:
        raise InputError("expected a mapping of variant names to lists of overrides", source="experiment.variants")
    check_variants(variants, "[feasibility=nfc]")
    keep = exp.get("keep") or {}
    keep_variant = keep.get("variant", next(iter(variants)))
    if keep_variant not in variants:
        raise InputError(f"not one of the variants ({', '.join(variants)})", source="experiment.keep.variant")
    keep_limit = keep.get("time_limit", float(cfg.time_limit))
    if isinstance(keep_limit, bool) or not isinstance(keep_limit, (int, float)) or not keep_limit > 0:
        raise InputError(f"expected seconds > 0, got {keep_limit!r}", source="experiment.keep.time_limit")
    scenes = exp.get("scenes", 100)
    if cfg.quick:
        q = exp.get("quick") or {}
        scenes = q.get("scenes", 2)
        variants = quick_variants(variants, q.get("variants"))
        if keep_variant not in variants:
            raise InputError(f"must include the keep variant {keep_variant!r}", source="experiment.quick.variants")
    if isinstance(scenes, bool) or not isinstance(scenes, int) or scenes < 1:
        raise InputError(f"expected a whole number >= 1, got {scenes!r}", source="experiment.scenes")
    seed = exp.get("scene_seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"expected a whole number >= 0, got {seed!r}", source="experiment.scene_seed")
    dvh = exp.get("dvh_checkpoint")
    if dvh is not None:
        if not isinstance(dvh, str) or not dvh:
            raise InputError(f"expected a checkpoint path, got {dvh!r}", source="experiment.dvh_checkpoint")
        for base in [v for v in variants if v.startswith("nfc_")]:
            variants[f"dvh_{base[4:]}"] = [*(o for o in variants[base] if not o.startswith("feasibility=")),
                                           "feasibility=dvh", f"checkers.dvh.checkpoint={dvh}"]
    part, parts = part_of(exp)
    # the keep variant first: it decides whether the others run
    order = [keep_variant, *(v for v in variants if v != keep_variant)]
    return {"variants": {v: variants[v] for v in order}, "keep": keep_variant, "keep_limit": float(keep_limit),
            "scenes": scenes, "scene_seed": seed, "ranges": ranges_from(exp.get("generator")),
            "part": part, "parts": parts, "name": str(exp.get("name", "random_unpack"))}


def run_random_unpack(ctx: RunContext) -> int:
    """Generate, keep and solve the scenes of this part; then write summary.md and the figures."""
    from rich.console import Console

    from tampkit.experiments.sweep import _base_overrides, _resume_rows, _warm, solve_isolated
    from tampkit.core.limits import LimitReached, TimeLimitOverrun
    from tampkit.from_config import load

    cfg, out = ctx.cfg, ctx.out_dir
    s = _settings(cfg)
    console = Console(stderr=True)
    base = [o for o in _base_overrides() if o.split("=")[0].lstrip("+~") not in ("domain", "time_limit")]
    results_path = out / "results.csv"
    rows = _resume_rows(results_path, s["name"], console, key=("variant", "problem"))
    done = {(str(r["variant"]), str(r["problem"])): r for r in rows}
    indices = my_share(range(s["scenes"]), s["part"], s["parts"])
    total = len(indices) * len(s["variants"])
    if rows:
        console.print(f"resuming {s['name']}: {len(rows)} runs already in {results_path}", soft_wrap=True)
    (out / "plans").mkdir(exist_ok=True)
    warmed: set = set()
    count = len(rows)
    for index in indices:
        name = f"scene_{index:03d}"
        scene = generate(s["scene_seed"], index, s["ranges"])
        pack = out / "scenes" / name
        kept = True
        for variant, ovs in s["variants"].items():
            if (variant, name) in done:
                kept = kept and (variant != s["keep"] or bool(done[(variant, name)]["solved"]))
                continue
            if not kept:
                break
            limit = s["keep_limit"] if variant == s["keep"] else float(cfg.time_limit)
            t0 = time.perf_counter()
            if scene is None:
                row = _rejected_row(s, variant, name, cfg, "no place for the goal table within max_tries")
            else:
                write_pack(scene, pack)
                run_cfg = ctx.compose([*base, *ovs, f"domain={pack}", f"time_limit={limit}"])
                try:
                    problem = load(run_cfg, ctx.registry)
                except (LimitReached, TimeLimitOverrun) as exc:
                    problem, why = None, str(exc)
                except TampkitError as exc:       # the scene itself is invalid (a table in the robot's way)
                    problem, why = None, str(exc)
                if problem is None:
                    row = _rejected_row(s, variant, name, cfg, why)
                else:
                    _warm(run_cfg, ctx.registry, problem, warmed)
                    result = solve_isolated(run_cfg, ctx.registry, problem)
                    if interrupts.requested():
                        raise KeyboardInterrupt
                    row = result_row(s["name"], variant, result)
                    if variant == s["keep"] and not result.solved:
                        row["reason"] = f"{REJECTED}: plain IDTMP did not solve it ({result.reason})"
                    write_json(out / "plans" / f"{name}_{variant}.json", result.document())
            row["problem"], row["seed"] = name, int(cfg.seed)
            row["resolution"] = float(cfg.resolution)
            rows.append(row)
            write_rows(results_path, rows)
            count += 1
            kept = kept and (variant != s["keep"] or bool(row["solved"]))
            verdict = (f"{row['plan_length']} actions" if row["solved"] else
                       ("REJECTED" if variant == s["keep"] else "NOT SOLVED") + f" ({row['reason']})")
            console.print(f"[{count}/{total}] {name} {variant:>13s}: {verdict}; plans refined "
                          f"{row.get('plans_refined', 0)}, motion calls {row.get('motion_calls', 0)}, total "
                          f"{float(row.get('total_time') or 0):.1f} s (wall {time.perf_counter() - t0:.1f} s)",
                          soft_wrap=True)
    for p in rebuild(out):
        console.print(f"wrote {p}", soft_wrap=True)
    keep_rows = {str(r["problem"]): r for r in rows if r["variant"] == s["keep"]}
    kept_names = {n for n, r in keep_rows.items() if r["solved"]}
    return 0 if all(r["solved"] for r in rows if str(r["problem"]) in kept_names) else 1


def _rejected_row(s: dict, variant: str, name: str, cfg: DictConfig, why: str) -> dict:
    return {"experiment": s["name"], "variant": variant, "domain": name, "strategy": "", "feasibility": "",
            "generalisation": "", "solved": False, "plan_length": "",
            "reason": f"{REJECTED}: {why.splitlines()[0] if why else 'not a valid scene'}"}


# --- the report --------------------------------------------------------------------------------

def kept_scenes(rows: list[dict]) -> tuple[list[str], list[dict], str | None]:
    """(kept scene names, the rows of rejected scenes, the keep variant) of a random_unpack table.

    The keep variant is the one each scene is solved by first, so it is the first row's.
    """
    keep = str(rows[0]["variant"]) if rows else None
    kept = sorted({str(r["problem"]) for r in rows if r["variant"] == keep and r["solved"]})
    rejected = [r for r in rows if r["variant"] == keep and not r["solved"]]
    return kept, rejected, keep


def summary_markdown(rows: list[dict], title: str) -> str:
    """The summary: scenes kept and rejected, per-variant medians, NFC against plain, the paper's figures."""
    kept, rejected, keep = kept_scenes(rows)
    scenes = sorted({str(r["problem"]) for r in rows})
    lines = [f"# {title}", "",
             f"{len(scenes)} scenes generated; {len(kept)} kept (solved by `{keep}` within the keep limit), "
             f"{len(rejected)} rejected. Medians per scene over the kept scenes; times in seconds on this machine.", ""]
    variants = list(dict.fromkeys(str(r["variant"]) for r in rows))
    on_kept = {v: [r for r in rows if r["variant"] == v and str(r["problem"]) in kept] for v in variants}
    lines += ["| variant | solved | plan length | plans refined | motion calls | motion s | total s | cpu s |",
              "|---|---|---|---|---|---|---|---|"]
    for v in variants:
        rs = on_kept[v]
        ok = [r for r in rs if r["solved"]]
        cells = [v, f"{len(ok)}/{len(rs)}" + (f" ({100 * len(ok) / len(rs):.0f} %)" if rs else "")]
        for key, fmt in (("plan_length", "{:.0f}"), ("plans_refined", "{:.0f}"), ("motion_calls", "{:.0f}"),
                         ("motion_time", "{:.2f}"), ("total_time", "{:.2f}"), ("cpu_time", "{:.2f}")):
            m = median(rs, key)
            cells.append(fmt.format(m) if m is not None else "-")
        lines.append("| " + " | ".join(cells) + " |")
    pairs = [(v[4:], v) for v in variants if v.startswith(("nfc_", "dvh_")) and v[4:] in variants]
    if pairs:
        lines += ["", "Learned screen against plain IDTMP, per kept scene (motion time saved: 1 - screened / "
                  "plain, summed over the scenes both solved; time ratios: medians of screened / plain, of wall "
                  "time and of the solving process's CPU time, which load on the machine inflates less):", "",
                  "| generalisation | screen | plans refined: plain / screened | motion calls: plain / screened | "
                  "motion time saved | total time ratio (median) | CPU time ratio (median) | same plan length |",
                  "|---|---|---|---|---|---|---|---|"]
        for base, screened in pairs:
            a = {str(r["problem"]): r for r in on_kept[base]}
            b = {str(r["problem"]): r for r in on_kept[screened]}
            both = [n for n in kept if n in a and n in b and a[n]["solved"] and b[n]["solved"]]
            if not both:
                continue
            ma = sum(float(a[n]["motion_time"]) for n in both)
            mb = sum(float(b[n]["motion_time"]) for n in both)
            ratios = [float(b[n]["total_time"]) / max(float(a[n]["total_time"]), 1e-9) for n in both]
            cpu = [float(b[n]["cpu_time"]) / max(float(a[n]["cpu_time"]), 1e-9) for n in both
                   if a[n].get("cpu_time") not in ("", None) and b[n].get("cpu_time") not in ("", None)]
            same = sum(1 for n in both if a[n]["plan_length"] == b[n]["plan_length"])
            lines.append(f"| {base} | {screened[:3]} | {median([a[n] for n in both], 'plans_refined'):.0f} / "
                         f"{median([b[n] for n in both], 'plans_refined'):.0f} | "
                         f"{median([a[n] for n in both], 'motion_calls'):.0f} / "
                         f"{median([b[n] for n in both], 'motion_calls'):.0f} | "
                         f"{100 * (1 - mb / ma):.1f} % | {statistics.median(ratios):.2f}x | "
                         f"{f'{statistics.median(cpu):.2f}x' if cpu else '-'} | {same}/{len(both)} |"
                         if ma > 0 else f"| {base} | {screened[:3]} | - | - | - | - | - | - |")
    lines += ["", "The paper (100 random Unpack scenes, its IDTMP and IDTMP-NFC): motion-planning problems per "
              f"scene {PAPER['refined_plain']} -> {PAPER['refined_nfc']}; {PAPER['motion_time_saved']} % of motion "
              f"time saved; {PAPER['solved_nfc']:.0f} % of the scenes solved by IDTMP-NFC (all by IDTMP).", ""]
    unsolved = [r for r in rows if str(r["problem"]) in kept and not r["solved"]]
    if unsolved:
        lines += ["Kept scenes a variant did not solve:", ""]
        lines += [f"- {r['problem']} {r['variant']}: {r['reason']}" for r in unsolved]
        lines.append("")
    if rejected:
        lines += ["Rejected scenes:", ""]
        lines += [f"- {r['problem']}: {r['reason']}" for r in rejected]
    return "\n".join(lines) + "\n"


def plot_distributions(rows: list[dict], path: Path, title: str) -> Path:
    """Box plots per variant of the kept scenes' plans refined, motion time and total time."""
    kept, _, _ = kept_scenes(rows)
    plt = pyplot()
    variants = list(dict.fromkeys(str(r["variant"]) for r in rows))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (key, label, log) in zip(axes, [("plans_refined", "plans refined per scene", False),
                                            ("motion_time", "motion time per scene (s)", True),
                                            ("total_time", "total time per scene (s)", True)]):
        data = [[max(float(r[key]), 1e-3) for r in rows if r["variant"] == v and str(r["problem"]) in kept
                 and r.get(key) not in ("", None)] or [float("nan")] for v in variants]
        ax.boxplot(data, showmeans=True)
        ax.set_xticks(range(1, len(variants) + 1), variants, rotation=20, fontsize=8)
        ax.set_title(label)
        if log:
            ax.set_yscale("log")
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"{title}: {len(kept)} kept scenes")
    fig.tight_layout()
    return save_png(fig, path)


def _packs(run_dir: Path, names: list[str]) -> list[Path]:
    """Pack folders of the named scenes, in run_dir/scenes or a part folder's scenes/."""
    out = []
    for n in names:
        found = next((p for p in [run_dir / "scenes" / n, *sorted(run_dir.glob(f"*/scenes/{n}"))]
                      if (p / "scene.yaml").is_file()), None)
        if found is not None:
            out.append(found)
    return out


def rebuild(run_dir: str | Path, sample: int = 10) -> list[Path]:
    """summary.md, distributions.png and scenes.png (a sample of kept scenes) from run_dir's results.csv."""
    run_dir = Path(run_dir)
    rows = read_results(run_dir)
    if any("problem" not in r or r["problem"] in ("", None) for r in rows):
        raise InputError("a row without its scene (column 'problem'): not a random_unpack results table",
                         source=str(run_dir / "results.csv"))
    title = str(rows[0].get("experiment", "random_unpack"))
    written = [write_atomic(run_dir / "summary.md", summary_markdown(rows, title)),
               plot_distributions(rows, run_dir / "distributions.png", title)]
    kept, _, _ = kept_scenes(rows)
    packs = _packs(run_dir, kept[:sample])
    if packs:
        from tampkit.experiments.random_scenes import plot_scenes

        written.append(plot_scenes(packs, run_dir / "scenes.png"))
    return written
