"""Splitting an experiment into independent jobs, and merging what the jobs wrote.

Every looping experiment (unpack_sweep, random_unpack, threshold_sweep) makes a list of runs and
takes only those whose position modulo `experiment.parts` equals `experiment.part`, so that
`tampkit run -m +experiment=NAME experiment.parts=4 experiment.part=0,1,2,3` with any Hydra launcher
(joblib for local processes, submitit for SLURM) runs the experiment as four jobs, each in its own
folder of the multirun. `tampkit report SWEEP_DIR` then merges the parts' results.csv into
SWEEP_DIR/results.csv (checking that they come from one experiment with one set of settings) and
builds the summary and figures from the whole.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence, TypeVar

from tampkit.core.errors import InputError

T = TypeVar("T")
PART_KEYS = ("experiment.part", "experiment.parts")


def part_of(exp: dict[str, Any]) -> tuple[int, int]:
    """(part, parts) from an experiment's settings, checked; (0, 1) when it is not split."""
    part, parts = exp.get("part", 0), exp.get("parts", 1)
    for key, v in (("parts", parts), ("part", part)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise InputError(f"expected a whole number, got {v!r}", source=f"experiment.{key}")
    if parts < 1:
        raise InputError(f"expected at least 1, got {parts}", source="experiment.parts")
    if not 0 <= part < parts:
        raise InputError(f"expected 0 <= part < parts ({parts}), got {part}", source="experiment.part")
    return part, parts


def my_share(items: Sequence[T], part: int, parts: int) -> list[T]:
    """The items this part runs: every parts-th one, starting at part."""
    return [x for i, x in enumerate(items) if i % parts == part]


def part_folders(run_dir: Path) -> list[Path]:
    """The sub-folders of run_dir holding a results.csv (the jobs of a multirun), in name order."""
    return sorted((p for p in run_dir.iterdir() if p.is_dir() and (p / "results.csv").is_file()),
                  key=lambda p: (len(p.name), p.name))


def merge_parts(run_dir: Path) -> Path:
    """Merge the results.csv of run_dir's part folders into run_dir/results.csv; returns it.

    The parts must be one experiment with one set of settings (their settings.json, less the part
    they ran); a row that two parts both hold is a fault. settings.json of the whole is written too,
    so that `tampkit report` works on the merged folder again.
    """
    from tampkit.experiments import settings as run_settings
    from tampkit.experiments.results import read_rows, write_rows
    from tampkit.io import write_json

    folders = part_folders(run_dir)
    if not folders:
        raise InputError("no results.csv here, nor in a sub-folder (the parts of a multirun)", source=str(run_dir))
    first = None
    rows: list[dict] = []
    seen: dict[tuple, Path] = {}
    for folder in folders:
        rec = run_settings.recorded(folder, PART_KEYS)
        if rec is None:
            raise InputError("holds results but no settings record", source=str(folder))
        if first is None:
            first = (folder, rec)
        elif (rec.experiment, rec.values) != (first[1].experiment, first[1].values):
            keys = sorted(k for k in set(rec.values) | set(first[1].values)
                          if rec.values.get(k) != first[1].values.get(k))
            what = f"settings {', '.join(keys[:5])}" if keys else f"experiment {rec.experiment!r}"
            raise InputError(f"is not a part of the same run as {first[0]} (they differ in {what})",
                             source=str(folder))
        for r in read_rows(folder / "results.csv"):
            key = (str(r["variant"]), str(r.get("problem", "")), r["resolution"], r["seed"])
            if key in seen:
                raise InputError(f"holds run {key} that {seen[key]} holds too (overlapping parts)",
                                 source=str(folder / "results.csv"))
            seen[key] = folder
            rows.append(r)
    assert first is not None
    doc = first[1].to_json()
    doc["parts"] = [f.name for f in folders]
    write_json(run_dir / run_settings.SETTINGS_FILE, doc)
    out = run_dir / "results.csv"
    write_rows(out, rows)
    return out
