"""results.csv: one row per solve, written atomically after every run, read back for resumes and reports."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field, fields
from pathlib import Path

from tampkit.core.errors import InputError
from tampkit.io import write_atomic
from tampkit.core.plan import SolveResult, SolveStats

STAT_FIELDS = list(SolveStats().to_json())
FIELDS = ["experiment", "variant", "problem", "domain", "resolution", "seed", "strategy", "feasibility",
          "generalisation", "solved", "plan_length", "reason", *STAT_FIELDS]
# The columns every complete row has; statistics added by later versions may be missing from old files.
KEY_FIELDS = ("experiment", "variant", "resolution", "seed", "solved", "reason")
_NUMBERS = {f.name for f in fields(SolveStats) if f.type in ("int", "float", "int | None", "float | None")}
_NUMBERS |= {"resolution", "seed", "plan_length"}   # resolution is empty for a domain without a scene
INTERRUPTED = "an interrupted run"


@dataclass
class ResultsFile:
    """The rows of a results.csv, and the lines that are not a complete result (line number, why)."""

    rows: list[dict] = field(default_factory=list)
    lines: list[int] = field(default_factory=list)          # the line of each row in the file
    rejected: list[tuple[int, str]] = field(default_factory=list)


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


def _parse(value: str):
    if value in ("True", "False"):
        return value == "True"
    try:
        return int(value)
    except ValueError:
        try:
            return float(value)
        except ValueError:
            return value


def row_problem(row: dict) -> str | None:
    """Why a parsed row is not a complete, valid result (None when it is one)."""
    missing = [k for k in KEY_FIELDS if k not in row]
    if missing:
        return f"missing column {missing[0]!r}"
    if not isinstance(row["solved"], bool):
        return f"solved: expected True or False, got {row['solved']!r}"
    if isinstance(row["seed"], bool) or not isinstance(row["seed"], int):
        return f"seed: expected an integer, got {row['seed']!r}"
    for k in _NUMBERS & set(row):
        v = row[k]
        if v != "" and (isinstance(v, bool) or not isinstance(v, (int, float))):
            return f"{k}: expected a number, got {v!r}"
    if not str(row["variant"]):
        return "variant: empty"
    # Older versions recorded an interrupted run as an unsolved row whose reason says so; it is
    # no result (only the reason's start: a strategy's own reason may mention the word)
    if not row["solved"] and str(row["reason"]).strip().lower().startswith(("interrupted", "keyboardinterrupt")):
        return INTERRUPTED
    return None


def load_results(path: Path) -> ResultsFile:
    """A results.csv's rows with numbers and booleans parsed; rows that are not a complete result
    are set aside in `rejected`. A file that cannot be read as CSV text is an InputError."""
    out = ResultsFile()
    if not path.is_file():
        return out
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            raw = []
            for r in reader:
                raw.append((reader.line_num, r))
            header = reader.fieldnames or []
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start}: {exc.reason}); not a results.csv tampkit wrote",
                         source=str(path)) from None
    except csv.Error as exc:
        raise InputError(f"not a CSV file ({exc})", source=str(path), line=reader.line_num) from None
    except OSError as exc:
        raise InputError(f"cannot be read ({exc.strerror or exc})", source=str(path)) from None
    if raw and not set(KEY_FIELDS) & set(header):
        raise InputError(f"no results.csv header (expected columns {', '.join(KEY_FIELDS)})",
                         source=str(path), line=1)
    for line, r in raw:
        if None in r or any(v is None for v in r.values()):
            out.rejected.append((line, "wrong number of fields"))
            continue
        parsed = {k: _parse(v) for k, v in r.items()}
        why = row_problem(parsed)
        if why is not None:
            out.rejected.append((line, why))
        else:
            out.rows.append(parsed)
            out.lines.append(line)
    return out


def read_rows(path: Path) -> list[dict]:
    """Rows of a results.csv, with numbers and booleans parsed; InputError at the first bad row
    (rows of interrupted runs, which older versions wrote, are left out: they are no result)."""
    loaded = load_results(path)
    for line, why in loaded.rejected:
        if why != INTERRUPTED:
            raise InputError(why if why != "wrong number of fields" else "malformed row (wrong number of fields)",
                             source=str(path), line=line)
    return loaded.rows
