"""`tampkit run`: Hydra's main over conf/config.yaml; one job solves once or runs an experiment.

Overrides are validated before Hydra starts, every value of a multirun sweep included, and the run
(or sweep) folder is made first, so a wrong key, value or folder is an exit-2 error naming it, as for
every other command, and no job starts. A job's exit status reaches the launching process directly
when the job runs in it, and through a file in the sweep folder when a launcher runs it elsewhere
(ExitStatusCallback); nothing is left in the system's temporary folder.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from hydra.errors import HydraException
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from tampkit.config import apply_shortcuts, compose, prepare_config_store, store_experiment_schemas, validate
from tampkit.core.errors import InputError, TampkitError
from tampkit.experiments import RunContext
from tampkit.experiments import settings as run_settings
from tampkit.io import write_atomic
from tampkit.plugins.manager import registry

_STATUS_NAME = ".tampkit-exit-status"
_GROUPS = ("domain", "strategy", "feasibility", "locations", "experiment")
_codes: list[int] = []                 # exit statuses of the jobs that ran in this process (not a multirun)
_multirun_status: list[Path] = []      # the status file of the multirun this process launched


class ExitStatusCallback(Callback):
    """Hydra callback (hydra.callbacks in conf/config.yaml): a multirun's jobs append their exit
    status to a file in the sweep folder, which the launching process reads and removes."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        """Create the (empty) status file before any job starts."""
        path = Path(str(config.hydra.sweep.dir)).absolute() / _STATUS_NAME
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("")
        _multirun_status.append(path)


def _make_folder(value: str, key: str) -> None:
    """Create the run or sweep folder now, so that one that cannot be made is bad input."""
    if "${" in value:
        return                        # an interpolation: Hydra resolves it
    p = Path(value).expanduser()
    if p.exists() and not p.is_dir():
        raise InputError("is a file, not a folder", source=f"{key}={value}")
    try:
        p.mkdir(parents=True, exist_ok=True)
        if not os.access(p, os.W_OK | os.X_OK):
            raise PermissionError(13, "permission denied")
    except OSError as exc:
        raise InputError(f"cannot make or write this folder ({exc.strerror or exc})", source=f"{key}={value}") from None


def _prevalidate(argv: list[str], reg) -> None:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    plain = [a for a in argv if not a.startswith("-")]
    multirun = any(a in ("-m", "--multirun") for a in argv)
    try:
        parsed = OverridesParser.create().parse_overrides(plain)
    except Exception as exc:
        raise InputError(str(exc).splitlines()[0], source="overrides") from None
    first, sweeps, folders = [], [], {}
    for o, text in zip(parsed, plain):
        key = o.get_key_element()
        if key.lstrip("+~").startswith("hydra"):
            if key in ("hydra.run.dir", "hydra.sweep.dir") and isinstance(o.value(), str):
                folders[key] = o.value()
            continue
        if o.is_sweep_override():
            values = list(dict.fromkeys(o.sweep_string_iterator()))
            if not values:
                continue
            first.append(f"{key}={values[0]}")
            sweeps.append((len(first) - 1, key, values[1:]))
        else:
            first.append(text)
    cfg = compose(first, reg)              # a sweep's first values stand in for the sweep
    for index, key, rest in sweeps:        # ... and each of its other values is checked in turn
        for value in rest:
            _check_value(cfg, first, index, key, value, reg)
    want = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    if want in folders:
        _make_folder(folders[want], want)


def _check_value(cfg: DictConfig, first: list[str], index: int, key: str, value: str, reg) -> None:
    """One value of a multirun sweep: a group choice is composed; a plain setting is set on the
    composed settings and validated (much faster, for range(0,1000))."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    bare = key.lstrip("+~")
    if key != bare or bare.split(".")[0] in _GROUPS and "." not in bare:
        trial = list(first)
        trial[index] = f"{key}={value}"
        compose(trial, reg)
        return
    parsed = OverridesParser.create().parse_overrides([f"{key}={value}"])[0].value()
    copy = cfg.copy()
    try:
        OmegaConf.update(copy, bare, parsed, merge=True)
    except Exception as exc:       # omegaconf's validation errors
        raise InputError(f"{str(exc).splitlines()[0]} (in the multirun sweep over {bare})", source=bare) from None
    validate(copy, reg)


def run_job(cfg: DictConfig) -> int:
    """One Hydra job: check the folder, record the settings, then solve once or run the experiment."""
    from hydra.core.hydra_config import HydraConfig

    out = Path(HydraConfig.get().runtime.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    reg = registry()
    spec = None
    if cfg.experiment is not None:
        runner = cfg.experiment.get("runner") or cfg.experiment.get("name")
        spec = reg.get("experiments", runner, key="experiment.runner")
    varies = spec.varies if spec is not None else ()
    validate(cfg, reg)
    apply_shortcuts(cfg)              # the config recorded and solved has strategy.* as the shortcuts set them
    lock = hold_folder(out)
    try:
        current = run_settings.of_config(cfg, varies)
        if spec is None or spec.solves:
            current = run_settings.with_inputs(current, cfg, reg)
        # before anything is written: results made otherwise are neither mixed with nor replaced
        run_settings.check(out, current, varies)
        run_settings.record(out, current)
        write_atomic(out / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
        ctx = RunContext(cfg, out, reg)
        if spec is None:
            from tampkit.experiments.sweep import run_single

            return run_single(ctx)
        return int(spec.run(ctx) or 0)
    finally:
        release_folder(lock)


LOCK_NAME = ".tampkit-run.lock"


def hold_folder(out: Path) -> tuple[int, Path] | None:
    """Take the run folder for this process (fcntl.flock on its lock file), or refuse, naming the run
    that holds it: two runs in one folder would mix their settings and results.

    The lock goes with the process: a run that is killed leaves the folder free (its lock file,
    which then stays, only says who had it last). Returns what release_folder needs (None where
    there is no flock).
    """
    try:
        import fcntl
    except ImportError:               # not POSIX: no lock
        return None
    path = out / LOCK_NAME
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise InputError(f"cannot make the run folder's lock file ({exc.strerror or exc})",
                             source=str(path)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.pread(fd, 400, 0).decode("utf-8", "replace").strip() or "another process"
            finally:
                os.close(fd)
            raise InputError(f"another run is using this folder: {holder}; wait for it to end, or use a new "
                             "folder (hydra.run.dir=DIR)", source=str(out)) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)                  # its holder removed it as it ended: take the new one
    import shlex
    import socket
    import time

    # main_with_hydra makes sys.argv ["tampkit run", *overrides] for the job
    line = (f"pid {os.getpid()} on {socket.gethostname()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}: "
            f"{shlex.join(['tampkit', 'run', *sys.argv[1:]])}")
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, (line[:380] + "\n").encode(), 0)
    except OSError:                   # a full disk: the lock holds all the same, without its note
        pass
    return fd, path


def release_folder(held: tuple[int, Path] | None) -> None:
    """Give the run folder back (what hold_folder returned): the lock file goes, then the lock."""
    if held is None:
        return
    fd, path = held
    try:
        path.unlink()                 # while still locked: a run waiting to open it finds it gone
    except OSError:
        pass
    os.close(fd)


def main_with_hydra(argv: list[str]) -> int:
    """Validate the overrides, then hand the command line to hydra.main."""
    import hydra

    from tampkit.domain_pack import expand_domain_overrides

    reg = registry()
    prepare_config_store(reg)
    store_experiment_schemas()        # `tampkit run` is where experiments run
    argv = expand_domain_overrides(argv)          # domain=PATH: a pack folder or a domain file
    if not any(a in ("--help", "-h", "--hydra-help", "--info") or a.startswith("--cfg") for a in argv):
        _prevalidate(argv, reg)

    @hydra.main(config_path="pkg://tampkit.conf", config_name="config", version_base="1.3")
    def _task(cfg: DictConfig) -> None:
        try:
            code = run_job(cfg)
        except TampkitError as exc:
            print(f"tampkit: error: {exc}", file=sys.stderr)
            _record(2)
            raise SystemExit(2) from None
        _record(code)

    saved = sys.argv
    sys.argv = ["tampkit run", *argv]
    _codes.clear()
    _multirun_status.clear()
    # Hydra turns an exception of its own (writing .hydra/config.yaml on a full disk) into a
    # traceback and exit status 1 unless HYDRA_FULL_ERROR is set; set, it reaches us as itself
    saved_full_error = os.environ.get("HYDRA_FULL_ERROR")
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        _task()
    except HydraException as exc:    # what the checks before Hydra starts let through (--cfg, --info)
        raise InputError(str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__,
                         source="overrides") from None
    except OSError as exc:          # the disk is full, the folder went away or became read-only
        raise TampkitError(f"{exc.filename or _failed_write(exc)}: cannot write the run's files "
                           f"({exc.strerror or exc})") from None
    finally:
        if saved_full_error is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = saved_full_error
        sys.argv = saved
        codes = list(_codes)
        for path in _multirun_status:
            try:
                codes += [int(x) for x in path.read_text().split() if x.strip().isdigit()]
            except OSError:
                pass
            path.unlink(missing_ok=True)
        _codes.clear()
        _multirun_status.clear()
    return max(codes, default=0)


def _failed_write(exc: BaseException) -> str:
    """The file a write that failed at its flush was for (such an OSError has no file name).

    Hydra writes its files with _save_config(cfg, filename, output_dir), whose frame the
    traceback still holds; any other writer is named by the run folder.
    """
    tb, where = exc.__traceback__, "the run folder"
    while tb is not None:
        names = tb.tb_frame.f_locals
        if "output_dir" in names and "filename" in names:
            where = str(Path(str(names["output_dir"])) / str(names["filename"]))
        tb = tb.tb_next
    return where


def _record(code: int) -> None:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    if hc.mode != RunMode.MULTIRUN:
        _codes.append(int(code))
        return
    path = Path(str(hc.sweep.dir)).absolute() / _STATUS_NAME
    try:
        # never created here: a job that outlives its launcher (killed) leaves no file behind
        fd = os.open(path, os.O_WRONLY | os.O_APPEND)
    except OSError:
        return
    try:
        os.write(fd, f"{int(code)}\n".encode())
    finally:
        os.close(fd)
