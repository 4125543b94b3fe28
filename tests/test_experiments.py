"""Experiments: the quick Unpack sweep writes its run directory; reports rebuild from results.csv."""

from __future__ import annotations

import csv

from tampkit.experiments.results import FIELDS


def test_quick_unpack_sweep_and_report(tampkit_cli, tmp_path):
    run = tmp_path / "sweep"
    r = tampkit_cli("run", "+experiment=unpack_sweep", "quick=true", f"hydra.run.dir={run}")
    assert r.returncode == 0, r.stderr[-3000:]
    for name in ("config.yaml", "results.csv", "summary.md", "sweep.png"):
        assert (run / name).is_file(), name
    rows = list(csv.DictReader(open(run / "results.csv")))
    assert len(rows) == 4                       # 2 resolutions x 1 seed x 2 variants
    assert set(FIELDS) <= set(rows[0])
    assert {r["variant"] for r in rows} == {"relevant", "state"}
    assert all(r["solved"] == "True" and r["plan_length"] == "6" for r in rows)
    summary = (run / "summary.md").read_text()
    assert "solver calls" in summary and "authors" in summary
    assert "resolution" in (run / "config.yaml").read_text()
    # resuming skips the runs already done
    r = tampkit_cli("run", "+experiment=unpack_sweep", "quick=true", f"hydra.run.dir={run}")
    assert r.returncode == 0 and "resuming" in r.stderr
    assert len(list(csv.DictReader(open(run / "results.csv")))) == 4
    # the report rebuilds summary and figure from results.csv alone
    (run / "summary.md").unlink()
    (run / "sweep.png").unlink()
    r = tampkit_cli("report", str(run))
    assert r.returncode == 0 and (run / "summary.md").is_file() and (run / "sweep.png").is_file()


def test_run_single_solve(tampkit_cli, tmp_path):
    run = tmp_path / "one"
    r = tampkit_cli("run", "domain=hanoi", f"hydra.run.dir={run}")
    assert r.returncode == 0, r.stderr
    assert (run / "plan.json").is_file() and (run / "results.csv").is_file()


def test_run_rejects_bad_overrides(tampkit_cli, tmp_path):
    r = tampkit_cli("run", "+experiment=unpack_sweep", "resolutoin=0.1", f"hydra.run.dir={tmp_path}/x")
    assert r.returncode == 2 and "resolutoin" in r.stderr and "Traceback" not in r.stderr
    r = tampkit_cli("run", "+experiment=nonesuch", f"hydra.run.dir={tmp_path}/y")
    assert r.returncode == 2 and "nonesuch" in r.stderr
    r = tampkit_cli("run", "-m", "seed=0,1", "resolution=-1", f"hydra.sweep.dir={tmp_path}/z")
    assert r.returncode == 2 and "resolution" in r.stderr


def test_report_on_bad_input(tampkit_cli, tmp_path):
    r = tampkit_cli("report", str(tmp_path))
    assert r.returncode == 2 and "results.csv" in r.stderr
    (tmp_path / "results.csv").write_text("variant,resolution\nx\n")
    r = tampkit_cli("report", str(tmp_path))
    assert r.returncode == 2 and "results.csv" in r.stderr and "Traceback" not in r.stderr


def test_multirun_exit_status_covers_every_job(tampkit_cli, tmp_path):
    r = tampkit_cli("run", "-m", "domain=blocksworld", "domain.problem=unsolvable", "max_horizon=4", "seed=0,1",
                    "hydra/launcher=joblib", f"hydra.sweep.dir={tmp_path}/m")
    assert r.returncode == 1, r.stderr[-2000:]
    r = tampkit_cli("run", "-m", "domain=blocksworld", "seed=0,1", "hydra/launcher=joblib",
                    f"hydra.sweep.dir={tmp_path}/n")
    assert r.returncode == 0, r.stderr[-2000:]
    assert (tmp_path / "n" / "0" / "plan.json").is_file() and (tmp_path / "n" / "1" / "plan.json").is_file()
