"""results.csv: one row per solve, written atomically after every run, read back for resumes and reports."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from tampkit.errors import InputError
from tampkit.io import write_atomic
from tampkit.tamp.result import SolveResult, SolveStats

STAT_FIELDS = list(SolveStats().to_json())
FIELDS = ["experiment", "variant", "domain", "resolution", "seed", "strategy", "feasibility",
          "generalisation", "solved", "plan_length", "reason", *STAT_FIELDS]


def result_row(experiment: str, variant: str, result: SolveResult) -> dict:
    """One results.csv row for a solve."""
    p = result.problem
    row = {"experiment": experiment, "variant": variant, "domain": p.get("domain"),
           "resolution": p.get("resolution"), "seed": p.get("seed"), "strategy": p.get("strategy"),
           "feasibility": p.get("feasibility"), "generalisation": p.get("generalisation"),
           "solved": result.solved, "plan_length": len(result.steps) if result.solved else "",
           "reason": result.reason}
    row.update(result.stats.to_json())
    return row


def write_rows(path: Path, rows: list[dict]) -> None:
    """Write results.csv atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    write_atomic(path, buf.getvalue())


def read_rows(path: Path) -> list[dict]:
    """Rows of a results.csv, with numbers and booleans parsed."""
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for i, r in enumerate(rows, start=2):
        if None in r or any(v is None for v in r.values()):
            raise InputError("malformed row (wrong number of fields)", source=str(path), line=i)
        parsed = {}
        for k, v in r.items():
            if v in ("True", "False"):
                parsed[k] = v == "True"
            else:
                try:
                    parsed[k] = int(v)
                except ValueError:
                    try:
                        parsed[k] = float(v)
                    except ValueError:
                        parsed[k] = v
        out.append(parsed)
    return out
