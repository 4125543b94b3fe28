"""Reading PDDL with unified-planning, with errors that name the file, the line and the fault."""

from __future__ import annotations

import re
import sys
import threading
import time
from pathlib import Path

from tampkit.core.errors import InputError
from tampkit.pddl.declarations import MAX_NESTING, check_declarations

_LINE = re.compile(r"line:?\s*(\d+),?\s*col:?\s*(\d+)")


def import_unified_planning() -> float:
    """Import unified-planning's reader and engines; the seconds it took (0 once imported).

    Process start-up, which solve statistics leave out, and which a size refusal of the scene
    never waits for. They come without ConfigSpace's or networkx's cost (tampkit.pddl.engines).
    """
    if "unified_planning.engines" in sys.modules and "unified_planning.io" in sys.modules:
        return 0.0
    t0 = time.perf_counter()
    from tampkit.pddl.engines import import_engines

    import_engines()
    return time.perf_counter() - t0


def _quiet_environment():
    from tampkit.pddl.engines import import_engines
    from unified_planning.environment import get_environment

    import_engines()
    env = get_environment()
    env.credits_stream = None
    return env


def _find(source: str, pattern: str, nth: int = 1) -> tuple[int | None, int | None]:
    """(line, column) of the nth match of a regex in a PDDL file, comments ignored; (None, None) if absent."""
    try:
        text = Path(source).read_text()
    except (OSError, UnicodeDecodeError):
        return None, None
    for k, line in enumerate(text.splitlines(), 1):
        code = line.split(";", 1)[0]
        for m in re.finditer(pattern, code, re.I):
            nth -= 1
            if nth == 0:
                return k, m.start(1) + 1 if m.groups() else m.start() + 1
    return None, None


def _known_fault(exc: Exception, source: str) -> InputError | None:
    """Faults unified-planning reports without a place: an undeclared type, a name declared twice."""
    text = str(exc).strip()
    if isinstance(exc, KeyError) and exc.args and isinstance(exc.args[0], str):
        name = exc.args[0]
        line, col = _find(source, rf"-\s*({re.escape(name)})(?![\w-])")
        if line is not None:
            return InputError(f"unknown type {name!r} (the domain's :types do not declare it)", source=source,
                              line=line, column=col)
        return InputError(f"unknown name {name!r} (not declared by the domain)", source=source)
    m = re.match(r"Name (\S+) already defined", text) or re.match(r"Type (\S+) is declared more than once", text)
    if m:
        name = m.group(1)
        line, col = _find(source, rf"(?<![\w?-])({re.escape(name)})(?![\w-])", nth=2)
        return InputError(f"{name!r} is declared twice (objects, constants, types, predicates and actions share "
                          "one namespace)", source=source, line=line, column=col)
    return None


def _fault(exc: Exception, source: str, domain=None) -> InputError:
    """Turn a unified-planning / pyparsing exception into an InputError naming file and line."""
    known = _known_fault(exc, source)
    if known is not None:
        return known
    line = getattr(exc, "lineno", None)
    col = getattr(exc, "col", None)
    text = str(exc).strip() or type(exc).__name__
    if line is None:
        m = _LINE.search(text)
        if m:
            line, col = int(m.group(1)), int(m.group(2))
    # pyparsing appends "(at char N), (line:L, col:C)"; the location is given separately.
    text = re.sub(r"\s*\(at char \d+\),?\s*\(line:\d+, col:\d+\)", "", text)
    text = re.sub(r"\s*found at line: \d+, col \d+ to line: \d+, col \d+", "", text)
    text = re.sub(r"\s*Error from line: \d+, col: \d+ to line: \d+, col: \d+\.?", "", text)
    m = re.match(r"Not able to handle: \((\S+)", text)
    if m and domain is not None:
        head = m.group(1).lower()
        known = {f.name.lower() for f in domain.fluents} | {a.name.lower() for a in domain.actions}
        if head not in known and not head.startswith(":"):
            text += f" (the domain declares no predicate {head!r})"
    kind = "syntax error" if type(exc).__name__ in ("ParseException", "ParseSyntaxException",
                                                    "SyntaxError") else "error"
    return InputError(f"{kind}: {text}", source=source, line=line, column=col)


def _check_file(path: Path, what: str) -> None:
    if not path.exists():
        raise InputError(f"{what} file not found", source=str(path))
    if not path.is_file():
        raise InputError(f"{what} is not a file", source=str(path))
    try:
        path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {what} file ({exc})", source=str(path)) from None


# unified-planning's parser (pyparsing) recurses about 40 Python frames per parenthesis level, so
# the default limit of 1,000 fails near 25 levels. Parsing runs in a thread with a big stack and a
# limit sized for MAX_NESTING levels (deeper files are refused before parsing).
_PARSE_FRAMES = 60 * MAX_NESTING + 2000
_PARSE_STACK = 512 * 1024 * 1024      # bytes of (virtual) stack for the parsing thread
_parse_lock = threading.Lock()


def parse_pddl(domain_file: str | Path, problem_file: str | Path | None = None):
    """unified-planning's PDDLReader.parse_problem, with room for formulas MAX_NESTING parentheses deep."""
    from unified_planning.io import PDDLReader

    args = [str(domain_file)] + ([str(problem_file)] if problem_file is not None else [])
    out: dict = {}

    def run() -> None:
        try:
            out["problem"] = PDDLReader().parse_problem(*args)
        except BaseException as exc:           # handed to the calling thread
            out["error"] = exc

    with _parse_lock:                           # the recursion limit is one for the whole process
        old_limit, old_stack = sys.getrecursionlimit(), threading.stack_size()
        try:
            sys.setrecursionlimit(max(old_limit, _PARSE_FRAMES))
            threading.stack_size(_PARSE_STACK)
            worker = threading.Thread(target=run, name="pddl-parse", daemon=True)
            worker.start()
        finally:
            threading.stack_size(old_stack)
        try:
            worker.join()
        finally:
            sys.setrecursionlimit(old_limit)
    if "error" in out:
        raise out["error"]
    return out["problem"]


def read_problem(domain_file: str | Path, problem_file: str | Path):
    """Parse a PDDL domain and problem into a unified-planning Problem.

    Declarations are checked first (tampkit.pddl.declarations: names, types, the domain's name,
    nesting), with file, line and column. On a parser fault the domain is parsed on its own, so
    that the fault is reported against the right file.
    """
    _quiet_environment()
    domain_file, problem_file = Path(domain_file), Path(problem_file)
    _check_file(domain_file, "domain")
    _check_file(problem_file, "problem")
    check_declarations(domain_file, problem_file)
    try:
        return parse_pddl(domain_file, problem_file)
    except Exception as fault:  # unified-planning raises many kinds; all are faults of a file
        try:
            domain = parse_pddl(domain_file)
        except Exception as exc:
            raise _fault(exc, str(domain_file)) from None
        raise _fault(fault, str(problem_file), domain) from None
