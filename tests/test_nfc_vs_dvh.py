"""nfc_vs_dvh (the paper's Table I): the quick run end to end, its resume, `tampkit report`, and bad settings."""

from __future__ import annotations

import csv
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import run_tampkit

# quick=true: 40 training and 20 held-out scenes, one epoch; a small query measurement keeps it fast
QUICK = ("run", "+experiment=nfc_vs_dvh", "quick=true", "experiment.query.batch=16", "experiment.query.repeats=2",
         "experiment.query.singles=4")
MODELS = ["nfc", "dvh", "dvh_wide", "nfc_shipped"]


def rows(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    """A finished quick run folder (copy it before changing it), made as an interrupted run and its resume.

    SIGTERM while the second model trains: exit 130, results.csv holds the first model's row only and no
    temporary file is left; the same command then makes the rest."""
    folder = tmp_path_factory.mktemp("table") / "run"
    p = subprocess.Popen([sys.executable, "-m", "tampkit", *QUICK, f"hydra.run.dir={folder}"], cwd=folder.parent,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen = []
    for line in p.stderr:
        seen.append(line)
        if line.startswith("training dvh ("):
            p.send_signal(signal.SIGTERM)
            break
    err = "".join(seen) + p.stderr.read()
    assert p.wait(timeout=60) == 130, err[-3000:]
    assert [r["model"] for r in rows(folder)] == ["nfc"]
    assert not [f for f in folder.rglob("*") if f.name.endswith(".tmp") or f.name.startswith(".tampkit")]
    r = run_tampkit(*QUICK, f"hydra.run.dir={folder}", cwd=folder.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "resuming nfc_vs_dvh: 1 of 4 models" in r.stderr and "training nfc" not in r.stderr
    return folder


@pytest.fixture
def run_copy(quick_run, tmp_path) -> Path:
    folder = tmp_path / "run"
    shutil.copytree(quick_run, folder)
    return folder


def test_the_quick_run_writes_table_one(quick_run):
    from tampkit.experiments.nfc_vs_dvh import FIELDS
    from tampkit.feasibility.checkpoint import read_checkpoint
    from tampkit.feasibility.costs import parameters

    got = rows(quick_run)
    assert list(got[0]) == FIELDS
    assert [r["model"] for r in got] == MODELS and all(r["status"] == "ok" for r in got)
    by = {r["model"]: r for r in got}
    assert [by[m]["pixels"] for m in MODELS] == ["100x100", "160x120", "320x240", "100x100"]
    # the same data for the three trained here: one training set, one held-out set, one epoch each
    trained = [by[m] for m in ("nfc", "dvh", "dvh_wide")]
    assert {r["dataset"] for r in trained} == {str(quick_run / "dataset")}
    assert {r["held_out"] for r in got} == {str(quick_run / "held_out")}
    assert {(r["train_scenes"], r["held_out_scenes"], r["epochs_run"]) for r in trained} == {("36", "20", "1")}
    for r in got:
        acc, ff, fi = float(r["accuracy"]), float(r["false_feasible"]), float(r["false_infeasible"])
        assert abs(acc + ff + fi - 1) < 1e-9 and 0 <= acc <= 1
        assert float(r["query_ms_batched"]) > 0 and float(r["query_ms_single"]) > 0
    # 10,000 samples in GiB: two channels at one byte per pixel; float32 channels and the 3-d feature
    assert float(by["dvh_wide"]["ram_gib_per_10k_bytes"]) == round(2 * 320 * 240 * 1e4 / 2**30, 4)
    assert float(by["nfc"]["ram_gib_per_10k"]) == round(4 * (2 * 100 * 100 + 3) * 1e4 / 2**30, 4)
    for m in ("nfc", "dvh", "dvh_wide"):
        ckpt = read_checkpoint(quick_run / "models" / f"{m}.safetensors")
        assert ckpt.arch.name == m and int(by[m]["parameters"]) == ckpt.card["parameters"] == parameters(ckpt.arch)
        held = ckpt.card["metrics"]["held_out"]
        assert held["scenes"] == 20 and abs(held["overall"]["accuracy"] - float(by[m]["accuracy"])) < 1e-9
        assert "held-out evaluation" in (quick_run / "models" / f"{m}.md").read_text()
        assert (quick_run / "predictions" / f"{m}.npz").is_file()
    png = (quick_run / "nfc_vs_dvh.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    summary = (quick_run / "summary.md").read_text()
    assert "Table I" in summary and "| NFC 0.5 x 0.5 m | paper | DVH 0.8 x 0.6 m | paper | DVH 1.6 x 1.2 m |" in summary
    assert "28,601" in summary and "134,201" in summary and "93.60 %" in summary    # the paper's figures beside
    assert "NFC 0.5 x 0.5 m against DVH 1.6 x 1.2 m" in summary and "![nfc_vs_dvh](nfc_vs_dvh.png)" in summary


def test_a_resume_makes_only_what_is_missing(run_copy):
    """The same command again trains nothing; a model whose checkpoint is gone is made again, the same."""
    before = rows(run_copy)
    r = run_tampkit(*QUICK, f"hydra.run.dir={run_copy}", cwd=run_copy.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "resuming nfc_vs_dvh: 4 of 4 models" in r.stderr and "training" not in r.stderr
    assert rows(run_copy) == before
    (run_copy / "models" / "dvh.safetensors").unlink()
    r = run_tampkit(*QUICK, f"hydra.run.dir={run_copy}", cwd=run_copy.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "dvh.safetensors is missing" in r.stderr and "resuming nfc_vs_dvh: 3 of 4 models" in r.stderr
    assert "training dvh " in r.stderr and "training nfc" not in r.stderr and "training dvh_wide" not in r.stderr
    after = rows(run_copy)
    assert [x["model"] for x in after] == MODELS
    # same seed, same data: the model made again has the rates it had
    assert after[1]["accuracy"] == before[1]["accuracy"] and after[1]["roc_auc"] == before[1]["roc_auc"]


def test_report_rebuilds_summary_and_figure(run_copy):
    summary = (run_copy / "summary.md").read_text()
    (run_copy / "summary.md").unlink()
    (run_copy / "nfc_vs_dvh.png").unlink()
    r = run_tampkit("report", str(run_copy), cwd=run_copy.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert (run_copy / "summary.md").read_text() == summary
    assert (run_copy / "nfc_vs_dvh.png").read_bytes()[:4] == b"\x89PNG"
    # a damaged row is exit 2 naming the file and line, nothing rewritten
    text = (run_copy / "results.csv").read_text().splitlines()
    head = text[0].split(",")
    cells = text[2].split(",")
    cells[head.index("accuracy")] = "lots"
    text[2] = ",".join(cells)
    (run_copy / "results.csv").write_text("\n".join(text) + "\n")
    r = run_tampkit("report", str(run_copy), cwd=run_copy.parent)
    assert r.returncode == 2 and "results.csv:3" in r.stderr and "accuracy" in r.stderr
    assert "Traceback" not in r.stderr and (run_copy / "summary.md").read_text() == summary


def test_bad_settings_are_exit_2(tmp_path):
    r = run_tampkit(*QUICK, "experiment.models=[nfc,resnet]", f"hydra.run.dir={tmp_path}/run", cwd=tmp_path)
    assert r.returncode == 2 and "experiment.models" in r.stderr and "resnet" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "run" / "dataset").exists()


@pytest.mark.parametrize("override, key", [
    ("experiment.held_out.seed=21", "experiment.held_out.seed"),          # the training set's: shared scenes
    ("+experiment.held_out.sise=5", "experiment.held_out.sise"),
    ("experiment.quick.epochs=0", "experiment.quick.epochs"),
    ("train.init=/nonexistent.safetensors", "train.init"),
    ("train.model.image=desk", "train.model.image"),
    ("experiment.held_out.path=DATASET", "experiment.held_out.path"),   # the training set itself
])
def test_bad_settings_are_refused_before_any_work(override, key, tmp_path):
    from tampkit.config import compose
    from tampkit.errors import InputError
    from tampkit.experiments import RunContext
    from tampkit.experiments.nfc_vs_dvh import run_nfc_vs_dvh
    from tampkit.plugins.manager import registry

    overrides = [o for o in QUICK[1:] if "=" in o] + [override.replace("DATASET", str(tmp_path / "dataset"))]
    ctx = RunContext(compose(overrides, registry()), tmp_path, registry())
    with pytest.raises(InputError) as err:
        run_nfc_vs_dvh(ctx)
    assert key in str(err.value)
    assert not list(tmp_path.iterdir())
