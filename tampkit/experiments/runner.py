"""`tampkit run`: Hydra's main over conf/config.yaml; one job solves once or runs an experiment.

Overrides are validated before Hydra starts (a sweep's first value stands in for the sweep), so a
wrong key or value is an exit-2 error naming the key, as for every other command.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from tampkit.config import compose, prepare_config_store
from tampkit.errors import InputError, TampkitError
from tampkit.experiments import RunContext
from tampkit.io import write_atomic
from tampkit.plugins.manager import registry

_STATUS_ENV = "TAMPKIT_JOB_STATUS_FILE"


def _prevalidate(argv: list[str]) -> None:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    plain = [a for a in argv if not a.startswith("-")]
    try:
        parsed = OverridesParser.create().parse_overrides(plain)
    except Exception as exc:
        raise InputError(str(exc).splitlines()[0], source="overrides") from None
    check = []
    for o, text in zip(parsed, plain):
        key = o.get_key_element()
        if key.lstrip("+~").startswith("hydra"):
            continue
        if o.is_sweep_override():
            first = next(iter(o.sweep_string_iterator()), None)
            if first is None:
                continue
            check.append(f"{key}={first}")
        else:
            check.append(text)
    compose(check, registry())


def run_job(cfg: DictConfig) -> int:
    """One Hydra job: write the composed config, then solve once or run the experiment."""
    from hydra.core.hydra_config import HydraConfig

    out = Path(HydraConfig.get().runtime.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    ctx = RunContext(cfg, out, registry())
    if cfg.experiment is None:
        from tampkit.experiments.sweep import run_single

        return run_single(ctx)
    runner = cfg.experiment.get("runner") or cfg.experiment.get("name")
    spec = ctx.registry.get("experiments", runner, key="experiment.runner")
    return int(spec.run(ctx) or 0)


def main_with_hydra(argv: list[str]) -> int:
    """Validate the overrides, then hand the command line to hydra.main."""
    import hydra

    from tampkit.domain_pack import expand_domain_overrides

    prepare_config_store(registry())
    argv = expand_domain_overrides(argv)          # domain=PATH: a pack folder or a domain file
    if not any(a in ("--help", "-h", "--hydra-help", "--info") or a.startswith("--cfg") for a in argv):
        _prevalidate(argv)

    # Jobs may run in other processes (joblib, submitit): each appends its exit status to a file.
    fd, status_file = tempfile.mkstemp(prefix="tampkit-status-", suffix=".txt")
    os.close(fd)
    os.environ[_STATUS_ENV] = status_file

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
    try:
        _task()
    finally:
        sys.argv = saved
        codes = [int(x) for x in Path(status_file).read_text().split() if x.strip().isdigit()]
        os.unlink(status_file)
        os.environ.pop(_STATUS_ENV, None)
    return max(codes, default=0)


def _record(code: int) -> None:
    path = os.environ.get(_STATUS_ENV)
    if path:
        with open(path, "a") as f:
            f.write(f"{int(code)}\n")
