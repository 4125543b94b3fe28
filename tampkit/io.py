"""Atomic file writing: write to a temporary name beside the target, then rename (figures too)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from tampkit.core.errors import InputError


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write data to path so that readers never see a half-written file."""
    path = Path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=str(path.parent))
    except OSError as exc:
        raise InputError(f"cannot write here ({exc.strerror or exc})", source=str(path)) from None
    try:
        with os.fdopen(fd, mode) as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())     # mkstemp makes 0600; outputs are ordinary files
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise InputError(f"cannot write here ({exc.strerror or exc})", source=str(path)) from None
        raise
    return path


def check_can_create(path: str | Path, source: str) -> None:
    """InputError (naming source) unless a file or folder can be created at path.

    The nearest existing folder above it decides, by a real probe: permission bits say nothing for
    root, or in /proc.
    """
    ancestor = Path(path).absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    try:
        fd, probe = tempfile.mkstemp(prefix=".tampkit-probe-", dir=str(ancestor))
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"cannot be written ({exc.strerror or exc})", source=source) from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_json(path: str | Path, obj) -> Path:
    """Write obj as indented JSON, atomically."""
    return write_atomic(path, json.dumps(obj, indent=2) + "\n")


def read_json(path: str | Path, what: str = "file"):
    """The JSON document in path; InputError naming the file (and line) if it cannot be read or parsed."""
    src = str(path)
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", source=src, line=exc.lineno, column=exc.colno) from None
    except RecursionError:
        raise InputError("JSON nested too deeply to read", source=src) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start}: {exc.reason})", source=src) from None
    except OSError as exc:
        raise InputError(f"cannot read the {what} ({exc.strerror or exc})", source=src) from None


def pyplot():
    """matplotlib's pyplot on the Agg backend (no display), imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path: str | Path, dpi: int = 110) -> Path:
    """Write a matplotlib figure as a PNG atomically and close it; returns path."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    pyplot().close(fig)
    return write_atomic(path, buf.getvalue())
