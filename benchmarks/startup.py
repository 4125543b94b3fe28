"""Benchmark: start-up, as whole processes, beside Fast Downward on the same problem.

Each command runs as a user runs it (the `tampkit` console script beside this interpreter, a new
process each time, from a scratch folder), `--runs` times, the commands taking turns so that a
change in the machine's load falls on all of them alike; the table gives each command's median
and its fastest run. Fast Downward is up-fast-downward's own driver with ``--alias seq-opt-lmcut``
(translator + search) on blocksworld p01, the problem `tampkit solve blocksworld p01` solves. The
machine's load average before and after is printed with the table: on a shared machine the
figures are only comparable within one run.

    python benchmarks/startup.py [--runs 5] [--markdown OUT.md] [--compare LABEL=PATH/TO/tampkit]

--compare adds another installation's console script (an older checkout's, say) to the same turns,
so that a before/after comparison shares the machine's load; its rows carry the label.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BLOCKS = ROOT / "domains" / "classical" / "blocksworld"
# (label, argv after the program, target: seconds, or a multiple of Fast Downward's median as "5x")
TAMPKIT = [("tampkit --help", ["--help"], 0.3),
           ("tampkit plugins", ["plugins"], 0.6),
           ("tampkit solve blocksworld p01", ["solve", "blocksworld", "p01"], "5x")]


def tampkit_program() -> list[str]:
    """The console script of this interpreter's environment (or `python -m tampkit` without one)."""
    script = Path(sys.executable).parent / "tampkit"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "tampkit"]


def fast_downward_command() -> list[str] | None:
    """Fast Downward's driver on blocksworld p01, or None when up-fast-downward is not installed."""
    try:
        import importlib.util

        spec = importlib.util.find_spec("up_fast_downward")
    except ImportError:
        return None
    if spec is None or spec.origin is None:
        return None
    driver = Path(spec.origin).parent / "downward" / "fast-downward.py"
    if not driver.is_file():
        return None
    return [sys.executable, str(driver), "--alias", "seq-opt-lmcut", str(BLOCKS / "domain.pddl"),
            str(BLOCKS / "p01.pddl")]


# The measured processes may write bytecode, as an installed package has it: with
# PYTHONDONTWRITEBYTECODE set (some sandboxes and CI images set it) every run would compile every
# module of tampkit and of Fast Downward's translator from source again.
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def timed(argv: list[str], cwd: Path) -> float:
    """Seconds of one whole process (it must exit 0)."""
    t0 = time.perf_counter()
    p = subprocess.run(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=300,
                       env=ENV)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(argv)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    return dt


def measure(runs: int, compare: list[tuple[str, str]] = ()) -> tuple[list[tuple[str, list[float], object]], str, str]:
    """(label, seconds of each run, target) per command, and the load average before and after."""
    program = tampkit_program()
    commands = [(label, program + args, target) for label, args, target in TAMPKIT]
    for name, script in compare:
        commands += [(f"{label} ({name})", [script] + args, target) for label, args, target in TAMPKIT]
    fd = fast_downward_command()
    if fd is not None:
        commands.append(("Fast Downward seq-opt-lmcut, blocksworld p01", fd, None))
    load_before = " ".join(f"{x:.2f}" for x in os.getloadavg())
    times: dict[str, list[float]] = {label: [] for label, _, _ in commands}
    with tempfile.TemporaryDirectory(prefix="tampkit-startup-") as tmp:
        folder = Path(tmp)
        for label, argv, _ in commands:          # one warm-up each: the file cache, .pyc files
            timed(argv, folder)
        for _ in range(runs):
            for label, argv, _ in commands:
                times[label].append(timed(argv, folder))
    load_after = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return [(label, times[label], target) for label, _, target in commands], load_before, load_after


def table(rows, load_before: str, load_after: str, runs: int) -> str:
    """The Markdown table of medians, fastest runs and targets."""
    fd = next((statistics.median(t) for label, t, _ in rows if label.startswith("Fast Downward")), None)
    lines = [f"Whole-process seconds, median and fastest of {runs} runs; load average (1, 5, 15 min) "
             f"{load_before} before, {load_after} after; {os.cpu_count()} CPUs; bytecode written by the warm-up runs"
             + (" (PYTHONDONTWRITEBYTECODE, set here, unset for them)" if "PYTHONDONTWRITEBYTECODE" in os.environ
                else "") + ".", "",
             "| command | median s | fastest s | target | met |", "|---|---|---|---|---|"]
    for label, t, target in rows:
        med = statistics.median(t)
        if target is None:
            goal, met = "", ""
        elif isinstance(target, str):
            if fd is None:
                goal, met = f"{target} Fast Downward (not installed)", "?"
            else:
                limit = float(target.rstrip("x")) * fd
                goal, met = f"<= {target} Fast Downward = {limit:.2f}", "yes" if med <= limit else \
                    f"no ({med / fd:.1f}x)"
        else:
            goal, met = f"<= {target}", "yes" if med <= target else f"no (+{med - target:.2f})"
        lines.append(f"| `{label}` | {med:.3f} | {min(t):.3f} | {goal} | {met} |")
    if fd is None:
        lines += ["", "Fast Downward (up-fast-downward) is not installed: tampkit's figures stand alone."]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs of each command (default 5)")
    ap.add_argument("--markdown", help="also write the table to this file")
    ap.add_argument("--compare", action="append", default=[], metavar="LABEL=PATH",
                    help="also time another tampkit console script, in the same turns")
    args = ap.parse_args()
    compare = []
    for item in args.compare:
        name, eq, path = item.partition("=")
        if not eq or not Path(path).is_file():
            ap.error(f"--compare {item}: expected LABEL=PATH to a tampkit console script")
        compare.append((name, path))
    rows, before, after = measure(max(1, args.runs), compare)
    text = table(rows, before, after, max(1, args.runs))
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
