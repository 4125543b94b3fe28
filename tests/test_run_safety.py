"""Runs and sweeps left unattended: interrupts write no row, resumes keep only complete results made
with the same settings, run folders never collide or replace another experiment's results, and bad
folders, files and multirun values are exit 2 without a traceback."""

from __future__ import annotations

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import as_from_a_terminal, run_tampkit

# A small sweep over the classical gripper pack: 4 variants x 1 resolution x 1 seed, a second each.
SWEEP = ("run", "+experiment=unpack_sweep", "domain=gripper", "experiment.resolutions=[0.1]",
         "experiment.seeds=[0]", "time_limit=60")


def rows(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def done_sweep(tmp_path_factory) -> Path:
    """A finished run folder of SWEEP (copy it before changing it)."""
    folder = tmp_path_factory.mktemp("sweep") / "run"
    r = run_tampkit(*SWEEP, f"hydra.run.dir={folder}", cwd=folder.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert len(rows(folder)) == 4 and (folder / "settings.json").is_file()
    return folder


@pytest.fixture
def sweep_copy(done_sweep, tmp_path) -> Path:
    folder = tmp_path / "run"
    shutil.copytree(done_sweep, folder)
    return folder


def children(pid: int) -> list[int]:
    """The live child processes of pid (not a child that has exited and waits to be reaped: a signal
    to that one is lost)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


@pytest.mark.parametrize("how", ["sigterm", "ctrl-c", "sigint-to-the-run"])
def test_an_interrupted_sweep_run_writes_no_row(tmp_path, how):
    """SIGTERM to tampkit, Ctrl-C (SIGINT to the whole process group) or SIGINT to the run's own
    process, while the run is inside the motion planner and z3: exit 130, no row for that run, results.csv the completed runs only, no
    temporary file left anywhere."""
    run, tmp = tmp_path / "run", tmp_path / "tmp"
    tmp.mkdir()
    # fast: the gripper pack; slow: Unpack at 0.02 m learning whole plans only (over a minute)
    cmd = [sys.executable, "-m", "tampkit", "run", "+experiment=unpack_sweep", "experiment.resolutions=[0.02]",
           "experiment.seeds=[0]", "~experiment.variants",
           '+experiment.variants={fast:["domain=gripper"],slow:["generalisation=plan"]}',
           "time_limit=300", f"hydra.run.dir={run}"]
    p = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=as_from_a_terminal,
                         start_new_session=True, env={**os.environ, "TMPDIR": str(tmp)})
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None:
        if (run / "results.csv").is_file() and len(rows(run)) == 1:
            break
        time.sleep(0.1)
    assert p.poll() is None, p.communicate()[1][-3000:]
    # the slow run's child exists once its problem is loaded (seconds on a loaded machine); a few
    # seconds later it is deep in the motion planner / z3
    while time.time() < deadline and p.poll() is None and not children(p.pid):
        time.sleep(0.05)
    time.sleep(3)
    t0 = time.time()
    if how == "sigterm":
        p.send_signal(signal.SIGTERM)
    elif how == "ctrl-c":
        os.killpg(p.pid, signal.SIGINT)
    else:                              # only the forked run is interrupted (inside OMPL or z3)
        kids = children(p.pid)
        while not kids and time.time() < deadline and p.poll() is None:
            time.sleep(0.05)          # the first child seen was the last run's, or a file reader's
            kids = children(p.pid)
        assert kids
        for k in kids:
            os.kill(k, signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        left = {k: (Path(f"/proc/{k}/stat").read_text()[:80] if Path(f"/proc/{k}/stat").exists() else "gone")
                for k in (kids if how == "sigint-to-the-run" else [])}
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        pytest.fail(f"the sweep did not end within 60 s of the signal ({how}); signalled children: {left}")
    took = time.time() - t0            # the busy child is killed, not waited for
    assert took < 20, (f"ended {took:.0f} s after the signal ({how}), exit status {p.returncode}, "
                       f"rows {[r['variant'] for r in rows(run)]}; stderr: {err[-2000:]}")
    assert p.returncode == 130, err[-3000:]
    assert "interrupted" in err and "Traceback" not in err
    assert [(r["variant"], r["solved"]) for r in rows(run)] == [("fast", "True")]
    assert not (run / "plans" / "slow_r0.02_s0.json").exists()
    assert not list(tmp.iterdir()), list(tmp.iterdir())
    assert not [f for f in run.iterdir() if f.name.startswith(".tampkit") or f.name.endswith(".tmp")]


def test_a_resume_drops_rows_that_are_no_result(sweep_copy):
    """Rows of interrupted runs (older versions wrote them), rows that do not parse and repeats are
    dropped with a note and run again; the others are skipped."""
    lines = (sweep_copy / "results.csv").read_text().splitlines()
    lines[1] = lines[1].replace(",True,3,,", ",False,,interrupted,")
    lines[2] = lines[2][:30]
    lines.append(lines[3])
    (sweep_copy / "results.csv").write_text("\n".join(lines) + "\n")
    r = run_tampkit(*SWEEP, f"hydra.run.dir={sweep_copy}", cwd=sweep_copy.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "dropping 3 row(s)" in r.stderr and "line 2: an interrupted run" in r.stderr
    assert "line 3: wrong number of fields" in r.stderr and "line 6: a repeat of line 4" in r.stderr
    assert "skipping 2 of 4 runs" in r.stderr
    got = rows(sweep_copy)
    assert len(got) == 4 and all(x["solved"] == "True" for x in got)
    assert sorted(x["variant"] for x in got) == ["nfc_relevant", "nfc_state", "relevant", "state"]


def test_a_resume_over_a_symbolic_domain(sweep_copy):
    """A domain without a scene has no resolution; its rows keep the sweep's, so a resume finds them."""
    assert {x["resolution"] for x in rows(sweep_copy)} == {"0.1"}
    r = run_tampkit(*SWEEP, f"hydra.run.dir={sweep_copy}", cwd=sweep_copy.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "skipping 4 of 4 runs" in r.stderr and len(rows(sweep_copy)) == 4


def test_a_resume_needs_the_same_settings(sweep_copy):
    before = (sweep_copy / "results.csv").read_bytes()
    r = run_tampkit(*SWEEP, "time_limit=30", f"hydra.run.dir={sweep_copy}", cwd=sweep_copy.parent)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"{sweep_copy}/results.csv: was made with time_limit=60.0; this run has time_limit=30.0" in r.stderr
    assert (sweep_copy / "results.csv").read_bytes() == before
    # more seeds (or quick=true) only choose which rows to make: a resume
    r = run_tampkit(*SWEEP, "experiment.seeds=[0,1]", f"hydra.run.dir={sweep_copy}", cwd=sweep_copy.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "skipping 4 of 8 runs" in r.stderr and len(rows(sweep_copy)) == 8


def test_a_run_never_replaces_another_experiments_results(sweep_copy):
    before = {f: (sweep_copy / f).read_bytes() for f in ("results.csv", "summary.md")}
    r = run_tampkit("run", "domain=gripper", f"hydra.run.dir={sweep_copy}", cwd=sweep_copy.parent)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "holds the results of experiment unpack_sweep" in r.stderr and "a single solve" in r.stderr
    assert {f: (sweep_copy / f).read_bytes() for f in before} == before
    assert not (sweep_copy / "plan.json").exists()


def test_unreadable_results_csv_is_bad_input(sweep_copy):
    with open(sweep_copy / "results.csv", "ab") as f:
        f.write(b"\xff\xfe garbage\n")
    for args in (("report", str(sweep_copy)), (*SWEEP, f"hydra.run.dir={sweep_copy}")):
        r = run_tampkit(*args, cwd=sweep_copy.parent)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-2000:]
        assert f"{sweep_copy}/results.csv: not UTF-8 text" in r.stderr


def test_two_runs_in_the_same_second_get_their_own_folders(tmp_path):
    cmd = [sys.executable, "-m", "tampkit", "run", "domain=gripper"]
    procs = [subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
             for _ in range(2)]
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read()[-2000:]
    folders = sorted((tmp_path / "outputs").glob("*/*"))
    assert len(folders) == 2, folders
    for f in folders:
        assert (f / "plan.json").is_file() and len(rows(f)) == 1
    assert {f.name.rsplit("-", 1)[1] for f in folders} == {str(p.pid) for p in procs}


def test_bad_run_folders_and_multirun_values_are_bad_input(tampkit_cli, tmp_path):
    (tmp_path / "a_file").write_text("")
    for key, value in (("hydra.run.dir", "/proc/x"), ("hydra.run.dir", f"{tmp_path}/a_file/run")):
        r = tampkit_cli("run", "domain=gripper", f"{key}={value}")
        assert r.returncode == 2 and f"{key}={value}" in r.stderr and "Traceback" not in r.stderr, r.stderr
    r = tampkit_cli("run", "-m", "domain=gripper", "seed=0,1", f"hydra.sweep.dir={tmp_path}/a_file")
    assert r.returncode == 2 and "is a file" in r.stderr
    # a later value of a multirun sweep is checked before the first job starts
    r = tampkit_cli("run", "-m", "domain=gripper", "seed=0,abc", f"hydra.sweep.dir={tmp_path}/m")
    assert r.returncode == 2 and "seed" in r.stderr and "'abc'" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "m").exists()
    r = tampkit_cli("run", "-m", "domain=gripper,nonesuch", f"hydra.sweep.dir={tmp_path}/n")
    assert r.returncode == 2 and "nonesuch" in r.stderr and not (tmp_path / "n").exists()
    r = tampkit_cli("run", "-m", "domain=gripper", "resolution=0.1,-1", f"hydra.sweep.dir={tmp_path}/o")
    assert r.returncode == 2 and "resolution" in r.stderr and not (tmp_path / "o").exists()


def test_a_multirun_leaves_no_status_file(tampkit_cli, tmp_path):
    """Job exit statuses reach `tampkit run -m` without a file in the temporary folder; the one in
    the sweep folder (for launchers that run jobs elsewhere) is removed."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {"TMPDIR": str(tmp)}
    r = tampkit_cli("run", "-m", "domain=blocksworld", "domain.problem=p01,unsolvable", "max_horizon=4",
                    f"hydra.sweep.dir={tmp_path}/m", env=env)
    assert r.returncode == 1, r.stderr[-2000:]
    r = tampkit_cli("run", "-m", "domain=gripper", "seed=0,1", f"hydra.sweep.dir={tmp_path}/n", env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert not list(tmp.iterdir())
    assert not list((tmp_path / "m").glob(".tampkit*")) and not list((tmp_path / "n").glob(".tampkit*"))
    assert (tmp_path / "n" / "1" / "settings.json").is_file()
