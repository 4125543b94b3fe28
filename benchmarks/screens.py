"""Learned screens against plain IDTMP on every shipped pack: is IDTMP-NFC ever slower?

    python benchmarks/screens.py                                  # every pack at 0.02 m, seeds 0-2
    python benchmarks/screens.py --packs unpack clutter --resolution 0.04
    python benchmarks/screens.py --checkpoint reject.safetensors  # a screen that is wrong (see --reject-all)
    python benchmarks/screens.py --reject-all                     # the shipped NFC doctored to reject every query
    python benchmarks/screens.py --inverted                       # ... or to answer 1 - p (wrong where surest)
    python benchmarks/screens.py --packs my/pack --resolution 0.04   # a pack folder of one's own

--packs takes shipped packs' names or pack folders (domain.pddl, problem.pddl, scene.yaml, as
`tampkit solve` takes them), so a pack of one's own is tried the same way; a row is named by the
folder's name.

Each run is a whole `tampkit solve` process (a fresh interpreter, as a user runs it) writing its plan
document; the table reports medians over the seeds of the document's `total_time` (parse, ground,
checker set-up, search, motion, verification), plans refined, motion time and the plan's length, and
the ratio IDTMP-NFC / plain in the same run, of wall time and of CPU time (`cpu_time`, the same span in
the solving process's CPU seconds, which load on the machine does not inflate). Variants run interleaved (plain, NFC, plain, NFC, ...)
so that load on this noisy 2-core machine falls on both alike. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

PACKS = ("unpack", "clutter", "regrasp", "pack", "stack")


_DOCTORED = {"reject-all": "doctored to reject every query", "inverted": "doctored to answer 1 - p"}


def _doctored(path: Path, how: str = "reject-all") -> Path:
    """The shipped NFC with its output layer set to answer p(feasible) = 2e-9 to everything
    ("reject-all"), or 1 - p where it answers p ("inverted": its surest answers are its wrong ones)."""
    import numpy as np
    from safetensors import safe_open
    from safetensors.numpy import save_file

    from tampkit.feasibility.learned import SHIPPED

    with safe_open(str(SHIPPED["nfc"]), framework="numpy") as f:
        meta, tensors = f.metadata(), {k: f.get_tensor(k) for k in f.keys()}
    last = max(int(k.split(".")[1]) for k in tensors if k.startswith("dense."))
    if how == "inverted":
        tensors[f"dense.{last}.weight"] = -tensors[f"dense.{last}.weight"]
        tensors[f"dense.{last}.bias"] = -tensors[f"dense.{last}.bias"]
    else:
        tensors[f"dense.{last}.weight"] = np.zeros_like(tensors[f"dense.{last}.weight"])
        tensors[f"dense.{last}.bias"] = np.full_like(tensors[f"dense.{last}.bias"], -20.0)
    save_file(tensors, str(path), metadata=meta)
    return path


def _run(pack: str, overrides: list[str], out: Path, timeout: float) -> dict:
    cmd = [str(Path(sys.executable).parent / "tampkit"), "solve", pack, *overrides, "--quiet", "--json", str(out)]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"solved": False, "error": "timeout"}
    if not out.is_file():
        return {"solved": False, "error": (r.stderr or r.stdout).strip()[-300:]}
    doc = json.loads(out.read_text())
    s = doc["stats"]
    return {"solved": doc["solved"], "length": len(doc["plan"]), "total": s["total_time"], "cpu": s["cpu_time"],
            "refined": s["plans_refined"], "motion": s["motion_time"], "solver": s["solver_calls"],
            "audits": s.get("screen_audits", 0), "falsified": s.get("screen_falsified", 0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--packs", nargs="+", default=list(PACKS))
    ap.add_argument("--resolution", type=float, default=0.02)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--generalisation", default="relevant")
    ap.add_argument("--checkpoint", help="checkers.nfc.checkpoint for the NFC runs (default: the shipped one)")
    ap.add_argument("--reject-all", action="store_true", help="use the shipped NFC doctored to reject everything")
    ap.add_argument("--inverted", action="store_true", help="use the shipped NFC doctored to answer 1 - p")
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--nfc-overrides", nargs="*", default=[], help="more overrides for the NFC runs, e.g. "
                    "strategy.screen_audits=0 (the screens' verdicts trusted until the last horizon)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        nfc = ["feasibility=nfc"]
        doctored = "reject-all" if args.reject_all else "inverted" if args.inverted else None
        ckpt = _doctored(tmp / f"{doctored}.safetensors", doctored) if doctored else args.checkpoint
        if ckpt:
            nfc.append(f"checkers.nfc.checkpoint={ckpt}")
        nfc += args.nfc_overrides
        rows = []
        for pack in args.packs:
            runs: dict[str, list[dict]] = {"plain": [], "nfc": []}
            for seed in range(args.seeds):
                base = [f"resolution={args.resolution}", f"seed={seed}", f"generalisation={args.generalisation}"]
                for name, extra in (("plain", []), ("nfc", nfc)):
                    res = _run(pack, base + extra, tmp / f"{Path(pack).name}-{name}-{seed}.json", args.timeout)
                    runs[name].append(res)
                    print(f"{pack} seed {seed} {name}: {res}", file=sys.stderr, flush=True)
            rows.append((Path(pack).name, runs))
    print(f"\n{len(args.packs)} packs at {args.resolution} m, `{args.generalisation}`, {args.seeds} seeds, "
          f"medians; NFC: {_DOCTORED.get(doctored) or ckpt or 'shipped'}"
          f"{' with ' + ' '.join(args.nfc_overrides) if args.nfc_overrides else ''}; "
          f"{os.cpu_count()} cores\n")
    print("| pack | plain: total s / refined / motion s / actions | NFC: total s / refined / motion s / actions "
          "| audits / falsified | NFC / plain: total (CPU) | same length |")
    print("|---|---|---|---|---|---|")
    for pack, runs in rows:
        cells = []
        for name in ("plain", "nfc"):
            ok = [r for r in runs[name] if r["solved"]]
            if len(ok) < len(runs[name]):
                cells.append(f"{len(ok)}/{len(runs[name])} solved")
                continue
            med = {k: statistics.median(r[k] for r in ok) for k in ("total", "cpu", "refined", "motion", "length",
                                                                      "audits", "falsified")}
            cells.append(med)
        if all(isinstance(c, dict) for c in cells):
            p, n = cells
            same = all(a["length"] == b["length"] for a, b in zip(runs["plain"], runs["nfc"]))
            print(f"| {pack} | {p['total']:.2f} / {p['refined']:g} / {p['motion']:.2f} / {p['length']:g} | "
                  f"{n['total']:.2f} / {n['refined']:g} / {n['motion']:.2f} / {n['length']:g} | "
                  f"{n['audits']:g} / {n['falsified']:g} | {n['total'] / p['total']:.2f} ({n['cpu'] / p['cpu']:.2f}) | "
                  f"{'yes' if same else 'NO'} |")
        else:
            print(f"| {pack} | {cells[0] if isinstance(cells[0], str) else 'ok'} | "
                  f"{cells[1] if isinstance(cells[1], str) else 'ok'} | | | |")


if __name__ == "__main__":
    main()
