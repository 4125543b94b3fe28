"""Run folders and the process around a run: one run per folder (a lock naming its holder), resumes
that compare inputs by content, a forked run that dies with its sweep, a signal after the work is
done, a full disk, exported packs, and settings refused before the search (replan's planner,
sampled yaws)."""

from __future__ import annotations

import csv
import os
import shutil
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from conftest import as_from_a_terminal, run_tampkit
from tampkit.errors import InputError

# a sweep of two one-second runs on the classical gripper pack (quick: the relevant variant at 0.1 and 0.06)
SWEEP = ("run", "+experiment=unpack_sweep", "quick=true", "experiment.quick.variants=[relevant]", "time_limit=60")


def rows(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def gripper_pack(tmp_path: Path, name: str = "gripper") -> Path:
    from tampkit.domain_pack import shipped_domains

    spec = next(s for s in shipped_domains() if s.name == "gripper")
    pack = tmp_path / name
    pack.mkdir(parents=True)
    shutil.copyfile(spec.domain, pack / "domain.pddl")
    shutil.copyfile(spec.problem, pack / "problem.pddl")
    return pack


def bad(r, *words: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout[-2000:], r.stderr[-2000:])
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr[-3000:]
    for w in words:
        assert w in r.stderr, (w, r.stderr[-2000:])


# -- one run per folder ---------------------------------------------------------------------------


def test_a_second_run_in_a_held_folder_is_refused_naming_the_holder(tmp_path):
    from tampkit.hydra_run import LOCK_NAME, hold_folder, release_folder

    folder = tmp_path / "run"
    folder.mkdir()
    held = hold_folder(folder)               # as a sweep that has started and not yet written anything
    try:
        assert f"pid {os.getpid()} on " in (folder / LOCK_NAME).read_text()
        r = run_tampkit("run", "domain=gripper", "seed=3", f"hydra.run.dir={folder}", cwd=tmp_path)
        bad(r, f"{folder}: another run is using this folder: pid {os.getpid()}", "hydra.run.dir=DIR")
        assert not (folder / "results.csv").exists() and not (folder / "settings.json").exists()
    finally:
        release_folder(held)
    assert not (folder / LOCK_NAME).exists()
    (folder / LOCK_NAME).write_text("pid 1 on a machine long gone")   # left by a run that was killed
    r = run_tampkit("run", "domain=gripper", f"hydra.run.dir={folder}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert not (folder / LOCK_NAME).exists()          # given back at the end


def test_two_sweeps_started_together_in_one_folder(tmp_path):
    folder = tmp_path / "run"
    first = subprocess.Popen([sys.executable, "-m", "tampkit", *SWEEP, "domain=gripper", f"hydra.run.dir={folder}"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        deadline = time.time() + 60
        while not (folder / "settings.json").exists() and first.poll() is None and time.time() < deadline:
            time.sleep(0.05)
        r = run_tampkit(*SWEEP, "domain=gripper", "generalisation=state", f"hydra.run.dir={folder}", cwd=tmp_path)
    finally:
        out, err = first.communicate(timeout=120)
    assert first.returncode == 0, err[-2000:]
    if r.returncode == 0:
        pytest.skip("the first sweep ended before the second started (a slow machine)")
    bad(r, "another run is using this folder", "tampkit run +experiment=unpack_sweep")
    assert {row["generalisation"] for row in rows(folder)} == {"relevant"}


# -- resumes compare inputs by content -------------------------------------------------------------


def test_a_resume_compares_the_problem_files_by_content(tmp_path):
    pack = gripper_pack(tmp_path)
    folder = tmp_path / "run"
    argv = ("run", f"domain={pack}", "time_limit=60", f"hydra.run.dir={folder}")
    assert run_tampkit(*argv, cwd=tmp_path).returncode == 0
    problem = pack / "problem.pddl"
    original = problem.read_text()
    problem.write_text(original.replace("(:init", "(:init ; edited\n", 1))
    r = run_tampkit(*argv, cwd=tmp_path)
    bad(r, "results.csv: the results here were made from other contents of domain.problem", "problem.pddl")
    problem.write_text(original)
    # the same contents in another place (same pack name) are the same input
    elsewhere = gripper_pack(tmp_path / "moved")
    r = run_tampkit("run", f"domain={elsewhere}", "time_limit=60", f"hydra.run.dir={folder}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]


# -- processes and signals ------------------------------------------------------------------------


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_forked_run_dies_with_its_killed_parent(tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent("""
        import os, time
        from tampkit.forked import run_forked
        run_forked(lambda: (print(os.getpid(), flush=True), time.sleep(120)), what="a sweep run")
    """))
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    assert _alive(child)
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    t0 = time.time()
    while _alive(child) and time.time() - t0 < 10:
        time.sleep(0.01)
    alive = _alive(child)
    if alive:
        os.kill(child, signal.SIGKILL)
    assert not alive, "the forked child outlived its parent"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_to_a_forked_run_the_moment_it_exists_is_an_interrupt(tmp_path, sig):
    """A signal that reaches the child while multiprocessing starts it, or while Python runs its
    at-fork hooks (which ignore exceptions), once ended it with a traceback ("died (exit status
    1)") or was lost, and the run went on to its end."""
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent(f"""
        import os, signal, threading, time
        from pathlib import Path
        from tampkit import interrupts
        from tampkit.forked import run_forked

        me, comm, shot = os.getpid(), Path("/proc/self/comm").read_text(), set()

        def first_child():
            # a fork of this process (its name), alive, not one shot before: not a helper that an
            # import ran (ldconfig, say), nor a child on its way out
            while True:
                for stat in Path("/proc").glob("[0-9]*/stat"):
                    try:
                        state, ppid = stat.read_text().rsplit(")", 1)[1].split()[:2]
                        pid = int(stat.parent.name)
                        if (int(ppid) == me and state != "Z" and pid not in shot
                                and (stat.parent / "comm").read_text() == comm):
                            shot.add(pid)
                            return pid
                    except (OSError, IndexError, ValueError):
                        pass

        interrupts.install()
        for _ in range(5):
            shooter = threading.Thread(target=lambda: os.kill(first_child(), signal.{sig}))
            shooter.start()
            t0 = time.time()
            try:
                run_forked(lambda: time.sleep(20), what="a sweep run")
                print("finished", flush=True)
            except KeyboardInterrupt:
                print("interrupt %.1f" % (time.time() - t0), flush=True)
            shooter.join()
    """))
    # started as from a shell: a parent that ignores SIGINT (a job started in the background, as a
    # CI run may be) passes that on to its runs by design
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=150,
                       preexec_fn=as_from_a_terminal)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-3000:]
    outcomes = r.stdout.split("\n")[:-1]
    assert [o.split()[0] for o in outcomes] == ["interrupt"] * 5, r.stdout
    assert all(float(o.split()[1]) < 10 for o in outcomes), r.stdout


def test_a_signal_after_the_command_is_done_changes_nothing(tmp_path):
    # the last moments of the process: Python puts its own handlers back to the defaults as it
    # shuts down, where a SIGTERM would kill a command that succeeded
    script = tmp_path / "late.py"
    script.write_text(textwrap.dedent("""
        import atexit, os, signal, sys
        sys.argv = ["tampkit", "plugins"]
        from tampkit.cli import main
        atexit.register(lambda: os.kill(os.getpid(), signal.SIGTERM))
        atexit.register(lambda: os.kill(os.getpid(), signal.SIGINT))
        raise SystemExit(main())
    """))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "Traceback" not in r.stderr and "KeyboardInterrupt" not in r.stderr, r.stderr
    assert "strategies:" in r.stdout


@pytest.fixture
def full_disk(tmp_path):
    """A tiny tmpfs, filled (root only): writes there fail with ENOSPC."""
    mount = tmp_path / "full"
    mount.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.decode().strip()})")
    try:
        fd = os.open(mount / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            while os.write(fd, b"\0" * 4096):
                pass
        except OSError:
            pass
        finally:
            os.close(fd)
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], capture_output=True)


def test_a_full_disk_under_hydras_own_files_is_exit_2(tmp_path, full_disk):
    r = run_tampkit("run", "domain=gripper", f"hydra.run.dir={full_disk / 'run'}", cwd=tmp_path)
    bad(r, "run/.hydra/config.yaml: cannot write the run's files (No space left on device)")


def test_a_sweep_run_whose_plan_cannot_be_written_has_no_row(tmp_path):
    folder = tmp_path / "run"
    blocked = folder / "plans" / "relevant_r0.06_s0.json"
    blocked.mkdir(parents=True)              # the second run's document cannot be put there
    r = run_tampkit(*SWEEP, "domain=gripper", f"hydra.run.dir={folder}", cwd=tmp_path, timeout=300)
    bad(r, "relevant_r0.06_s0.json")
    assert [(row["variant"], row["resolution"]) for row in rows(folder)] == [("relevant", "0.1")]
    assert (folder / "plans" / "relevant_r0.1_s0.json").is_file()


def test_standard_output_on_a_full_device_is_exit_2(tmp_path):
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "tampkit", "plugins"], stdout=full, stderr=subprocess.PIPE,
                           text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "No space left on device" in r.stderr, r.stderr


# -- export, planners, yaws -----------------------------------------------------------------------


def test_export_to_a_folder_it_cannot_make_is_exit_2(tmp_path):
    (tmp_path / "afile").write_text("x")
    for target in (tmp_path / "afile" / "pack", Path("/proc/no/such/pack")):
        r = run_tampkit("export", "unpack", str(target), cwd=tmp_path)
        bad(r, str(target))


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_exported_packs_get_ordinary_modes(tmp_path, umask):
    script = f"import os, sys; os.umask({umask}); sys.argv = ['tampkit', 'export', 'unpack', 'pack']; " \
             "from tampkit.cli import main; main()"
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    pack = tmp_path / "pack"
    assert stat.S_IMODE(pack.stat().st_mode) == 0o777 & ~umask
    assert {stat.S_IMODE(f.stat().st_mode) for f in pack.iterdir()} == {0o666 & ~umask}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".pack.")]


def test_replan_with_a_planner_that_cannot_read_the_domain_is_exit_2(tmp_path):
    r = run_tampkit("solve", "unpack", "strategy=replan", "strategy.planner=pyperplan", "time_limit=60",
                    cwd=tmp_path, timeout=120)
    bad(r, "strategy.planner: pyperplan cannot plan for this domain", "existential_conditions",
        "strategy.planner=fast-downward")


@pytest.mark.parametrize("yaws", ["[inf]", "[0,nan]", "[0,-inf]"])
def test_sampled_yaws_must_be_finite(yaws):
    """Refused by the settings dataclass, naming the key, from the command line's values or a scene's."""
    from tampkit.core.settings import build
    from tampkit.tamp.settings import settings_object
    from tampkit.world.locations import SAMPLED

    values = [float(v) for v in yaws.strip("[]").split(",")]
    with pytest.raises(InputError, match=r"locations.sampled.yaws: yaws\[\d\]: expected a finite angle"):
        settings_object(SAMPLED.settings, {"count": 2, "yaws": values, "margin": 0.0}, "locations.sampled")
    with pytest.raises(InputError, match=r"scene: locations.yaws: yaws\[\d\]: expected a finite angle"):
        settings_object(SAMPLED.settings, {"yaws": values}, "scene: locations")
    with pytest.raises(InputError, match="locations.sampled.yaws: yaws.0.: expected a finite angle"):
        build(SAMPLED.settings, {"count": 2, "yaws": [10 ** 400]}, "locations.sampled")


def test_sampled_yaws_on_the_command_line(tmp_path):
    r = run_tampkit("solve", "unpack", "resolution=0.1", "locations=sampled", "locations.sampled.yaws=[0,inf]",
                    cwd=tmp_path, timeout=120)
    bad(r, "locations.sampled.yaws: yaws[1]: expected a finite angle in degrees, got inf")
