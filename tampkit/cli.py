"""The `tampkit` command: run, solve, check, replay, view, report, dataset, plugins.

Every command has its own `--help` (`tampkit COMMAND --help`, or `tampkit help COMMAND`), made from
the same `Command` table that docs/cli.md is generated from, so the two cannot drift apart.
Exit status: 0 solved (or done), 1 no plan within the limits, 2 bad input (a message naming the
file, line or key; no traceback), 70 an internal error (a bug: the traceback, and the plugin whose
code raised, if one did), 130 interrupted.
"""

from __future__ import annotations

import errno
import math
import os
import signal
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from tampkit.core.errors import InputError, PluginError, TampkitError, brief
from tampkit.core.limits import LimitReached, TimeLimitOverrun

# time_limit bounds the whole command, start-up included: main() restarts this clock per call
_STARTED = time.perf_counter()

# an unexpected exception: a bug (sysexits.h's EX_SOFTWARE), never confused with "no plan" (1)
EXIT_INTERNAL_ERROR = 70


@dataclass(frozen=True)
class Option:
    """A command-line option: --name [METAVAR] and what it does."""

    name: str
    metavar: str | None          # None: a flag without a value
    help: str


@dataclass(frozen=True)
class Command:
    """A subcommand: its synopsis, what it does, its options and example command lines."""

    name: str
    synopsis: str
    summary: str
    description: str
    options: tuple[Option, ...]
    examples: tuple[str, ...]
    overrides: bool = False      # takes key=value settings
    run: Callable[[list[str]], int] | None = None


_OVERRIDES_HELP = ("key=value settings (any order, before or after the options), e.g. resolution=0.02 "
                   "seed=3 feasibility=nfc checkers.motion.planner=RRT; docs/configuration.md lists every key")

_DOMAIN_HELP = ("DOMAIN is a registered domain (`tampkit plugins` lists them), a pack folder (domain.pddl, "
                "problem.pddl or p01.pddl ..., scene.yaml for TAMP), or a domain file; PROBLEM a problem file "
                "(or a problem's name in the pack); --scene a scene file (default: scene.yaml beside the domain).")


class _Help(Exception):
    """Raised by --help inside a command: print that command's help and exit 0."""


def _output_path(value: str, option: str, inputs: tuple[str | None, ...] = ()) -> Path:
    """An output file's path, refused before any long work: a folder, an input file, or a place
    that cannot be written (so that a long solve never ends with its plan lost)."""
    p = Path(value)
    if p.is_dir():
        raise InputError("is a folder; give a file name", source=f"{option} {value}")
    for f in inputs:
        if f is not None and Path(f).exists() and p.exists() and p.resolve() == Path(f).resolve():
            raise InputError("names an input file; it would be overwritten", source=f"{option} {value}")
    ancestor = p.absolute().parent       # missing folders are created; the nearest existing one decides
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"{ancestor} is a file, so no folder can be made there", source=f"{option} {value}")
    if not os.access(ancestor, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InputError("cannot be written (permission denied)", source=f"{option} {value}")
    return p


def _err(msg: str) -> None:
    print(f"tampkit: error: {msg}", file=sys.stderr)


def _split(argv: list[str], command: Command) -> tuple[list[str], dict[str, str | bool], list[str]]:
    """Positional arguments, options and overrides, in any order (options as in command.options)."""
    import difflib

    options = {o.name: o.metavar is not None for o in command.options}
    positional, opts, overrides = [], {}, []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-h", "--help"):
            raise _Help()
        if a.startswith("--"):
            name, eq, val = a[2:].partition("=")
            if name not in options:
                close = difflib.get_close_matches(name, list(options), n=1)
                hint = f"did you mean --{close[0]}? " if close else ""
                raise InputError(f"unknown option --{name} ({hint}options of `tampkit {command.name}`: "
                                 f"{', '.join('--' + o for o in options) or 'none'}; "
                                 f"`tampkit {command.name} --help`)", source="command line")
            if options[name]:
                if not eq:
                    i += 1
                    if i >= len(argv):
                        raise InputError(f"--{name} needs a value", source="command line")
                    val = argv[i]
                opts[name] = val
            elif eq:
                raise InputError(f"--{name} takes no value", source="command line")
            else:
                opts[name] = True
        elif (a[:1] in "+~" or "=" in a) and not a.startswith("(") and not Path(a).exists():
            overrides.append(a)         # key=value, +key=value, ~key
        else:
            positional.append(a)
        i += 1
    if overrides and not command.overrides:
        raise InputError(f"`tampkit {command.name}` takes no settings (got {' '.join(overrides)})",
                         source="command line")
    return positional, opts, overrides


def command_help(cmd: Command, width: int = 100) -> str:
    """The text `tampkit COMMAND --help` prints."""
    wrap = lambda text, indent="  ": textwrap.fill(text, width, initial_indent=indent, subsequent_indent=indent,
                                                  break_on_hyphens=False)
    lines = [f"usage: tampkit {cmd.synopsis}", "", wrap(cmd.description, "")]
    if cmd.options:
        lines += ["", "options:"]
        for o in cmd.options:
            head = f"--{o.name}" + (f" {o.metavar}" if o.metavar else "")
            body = textwrap.wrap(o.help, width - 26, break_on_hyphens=False)
            lines.append(f"  {head:22s}  {body[0]}")
            lines += [" " * 26 + b for b in body[1:]]
    lines.append(f"  {'-h, --help':22s}  this help")
    if cmd.overrides:
        lines += ["", "settings:", wrap(_OVERRIDES_HELP)]
    if cmd.examples:
        lines += ["", "examples:"] + [f"  {e}" for e in cmd.examples]
    return "\n".join(lines)


def usage() -> str:
    """The global usage: every command with its one-line summary."""
    lines = ["usage: tampkit COMMAND [ARGS...]   (tampkit COMMAND --help: a command's options and examples)",
             "", "commands:"]
    for c in COMMANDS.values():
        lines.append(f"  {c.name:9s} {c.summary}")
    lines += ["", f"exit status: 0 solved or done, 1 no plan within the limits, 2 bad input, "
                  f"{EXIT_INTERNAL_ERROR} internal error (a bug), 130 interrupted",
              "documentation: docs/README.md (the user guide)"]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------


def _domain_settings(domain: str, problem: str | None, scene: str | None) -> tuple[list[str], dict]:
    """How DOMAIN/PROBLEM/--scene select the problem: overrides and domain.* values (set after composition)."""
    from tampkit.domain_pack import is_registered_name, looks_like_path, pack_files, pack_settings
    from tampkit.plugins.manager import registry

    reg = registry()
    values: dict[str, str | None] = {}
    # a registered name wins over a local folder of that name (a note says so: config.compose)
    if is_registered_name(domain, reg.domains):
        if problem is not None:
            values["problem"] = problem
        if scene is not None:
            if not Path(scene).is_file():
                raise InputError("scene file not found", source=f"--scene {scene}")
            values["scene"] = str(Path(scene).resolve())
        return [f"domain={domain}"], values
    if not looks_like_path(domain):
        import difflib

        close = difflib.get_close_matches(domain, list(reg.domains), n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise InputError(f"no registered domain and no file or folder called {domain!r} ({hint}domains: "
                         f"{', '.join(sorted(reg.domains))})", source="DOMAIN")
    return [], pack_settings(pack_files(domain, problem, scene))


def _compose_for(domain: str, problem: str | None, scene: str | None, overrides: list[str]):
    from tampkit.config import compose
    from tampkit.plugins.manager import registry

    extra, values = _domain_settings(domain, problem, scene)
    return compose(extra + overrides, registry(), domain=values)


def cmd_solve(argv: list[str]) -> int:
    """tampkit solve DOMAIN [PROBLEM] [--scene S] [--json OUT] [--quiet] [SETTINGS]."""
    pos, opts, overrides = _split(argv, COMMANDS["solve"])
    if not pos:
        raise InputError("missing DOMAIN (a registered name, a pack folder or a domain file)", source="command line")
    if len(pos) > 2:
        raise InputError(f"unexpected arguments {pos[2:]} (usage: tampkit {COMMANDS['solve'].synopsis})",
                         source="command line")
    cfg = _compose_for(pos[0], pos[1] if len(pos) > 1 else None, opts.get("scene"), overrides)  # type: ignore[arg-type]
    if "json" in opts:
        d = cfg.domain
        _output_path(str(opts["json"]), "--json", (*pos, opts.get("scene"), d.file, d.problem, d.scene))  # type: ignore[arg-type]

    from tampkit.io import write_json
    from tampkit.plugins.manager import registry
    from tampkit.from_config import solve

    live = sys.stderr.isatty() and not cfg.verbose and not opts.get("quiet")

    def progress(ev: dict) -> None:
        if cfg.verbose:
            p = "" if ev.get("probability") is None else f" (p = {ev['probability']:.3f})"
            if ev.get("outcome") == "audited":
                at, why = ev["refiner_step"], ev["refiner_reason"]
                found = {"confirmed": f"the refiner fails it too ({why})",
                         "falsified": "the refiner finds it feasible" + (
                             f"; step {at + 1} fails ({why})" if at is not None else ", and the whole plan"),
                         "inconclusive": f"the refiner fails step {(at or 0) + 1} before it ({why})"}[ev["verdict"]]
                print(f"  audit    (horizon {ev['horizon']}): {ev['checker']}'s rejection of {ev['failed']}{p} "
                      f"{ev['verdict']}: {found}", file=sys.stderr)
            elif ev.get("outcome") == "screened":
                print(f"  plan {ev['plans_tried']:4d} (horizon {ev['horizon']}): {ev['failed']} rejected by "
                      f"{ev['checker']}{p}", file=sys.stderr)
            elif ev.get("failed") is not None:
                print(f"  plan {ev['plans_tried']:4d} (horizon {ev['horizon']}): {ev['failed']} infeasible: "
                      f"{ev['reason']}", file=sys.stderr)
            elif ev.get("outcome") == "refused":
                print(f"  plan {ev['plans_tried']:4d} (horizon {ev['horizon']}): every step feasible, refused "
                      f"by the final check: {ev['reason']}", file=sys.stderr)
        elif live:
            print(f"\r  plans tried {ev['plans_tried']}, horizon {ev['horizon']}, solver calls "
                  f"{ev['solver_calls']} ... ", end="", file=sys.stderr, flush=True)

    result = solve(cfg, registry(), progress, started=_STARTED)
    if live:
        print("\r\033[K", end="", file=sys.stderr, flush=True)
    # the document first: a reader that stops early (`| head`) must not cost the user the plan
    path = write_json(str(opts["json"]), result.document()) if "json" in opts else None
    # --quiet still says what came of it: the one line, never nothing at all
    print(result.headline() if opts.get("quiet") else result.text())
    if path is not None:
        print(f"plan document: {path}")
    return 0 if result.solved else 1


def cmd_check(argv: list[str]) -> int:
    """tampkit check DOMAIN [PROBLEM] "(action args)"... [--held BODY] [--scene S] [--json] [SETTINGS]: one query.

    The last action is asked; the ones before it (and, with --held, a pick of that body) are first
    walked from the initial state, each refined, so that a place can be asked with its body in hand.
    """
    pos, opts, overrides = _split(argv, COMMANDS["check"])
    import json

    from tampkit.tamp.settings import plain
    from tampkit.plugins.manager import registry
    from tampkit.tamp.pipeline import build_pipeline
    from tampkit.from_config import load

    actions = [p for p in pos if p.strip().startswith("(")]
    files = [p for p in pos if not p.strip().startswith("(")]
    if not actions or not 1 <= len(files) <= 2:
        raise InputError(f'usage: tampkit {COMMANDS["check"].synopsis} (the action in parentheses, '
                         'e.g. "(pick-up red region1_0_0 pz)")', source="command line")
    problem_arg = files[1] if len(files) > 1 else opts.get("problem")
    cfg = _compose_for(files[0], problem_arg, opts.get("scene"), overrides)  # type: ignore[arg-type]
    problem = load(cfg, registry())
    if problem.interface is None:
        raise InputError(f"domain {problem.name!r} has no scene: nothing geometric to check (give --scene)",
                         source="DOMAIN")
    ground = []
    for text in actions:
        try:
            ground.append(problem.task.action(text))
        except KeyError:
            import difflib

            names = [str(a) for a in problem.task.actions]
            close = difflib.get_close_matches(text, names, n=3, cutoff=0.5)
            hint = f"did you mean {', '.join(close)}?" if close else \
                f"e.g. {names[0] if names else 'none'}"
            raise InputError(f"no ground action {text} at resolution {cfg.resolution} (pruned as unreachable, "
                             f"or misspelt; {hint})", source="ACTION") from None
    *before, action = ground
    iface = problem.interface
    held = opts.get("held")
    if held is not None and str(held) not in {b.name for b in problem.scene.movable}:
        raise InputError(f"no movable body {held!r} (movable: {', '.join(b.name for b in problem.scene.movable)})",
                         source="--held")
    if not before and held is None:
        state = iface.initial_state()
        if not problem.task.applicable(action, problem.task.init):
            raise InputError(f"{action} is not applicable in the initial state", source="ACTION")
        query = iface.query(action, state)
        if query is None:
            print(f"{action}: no geometry (kind 'other'): feasible")
            return 0
    pipeline, _ = build_pipeline(list(plain(cfg.feasibility.pipeline)), registry(), problem.scene,
                                 plain(cfg.checkers) or {}, int(cfg.seed))
    try:
        walked = []
        if before or held is not None:
            done = _walk_before(problem, pipeline, before, str(held) if held is not None else None, action)
            if isinstance(done, str):        # a step before the asked one was refused
                print(done)
                return 1
            walked, atoms, state = done
            if not problem.task.applicable(action, atoms):
                raise InputError(f"{action} is not applicable after {', '.join(str(a) for a in walked)}",
                                 source="ACTION")
            query = iface.query(action, state)
            if query is None:
                print(f"{action}: no geometry (kind 'other'): feasible")
                return 0
        answers = pipeline.answers(query)
    finally:
        pipeline.close()
    final = answers[-1]
    if opts.get("json"):
        doc = {"action": str(action), "kind": query.kind, "body": query.body,
               "direction": query.direction, "location": query.location, "region": query.region,
               "held": query.held, "feasible": final.feasible,
               "answers": [{"checker": r.checker, "feasible": r.feasible, "probability": r.probability,
                            "culprits": list(r.culprits), "reason": r.reason, "time": r.time,
                            "waypoints": len(r.trajectory or [])} for r in answers]}
        if walked:
            doc["after"] = [str(a) for a in walked]
        print(json.dumps(doc, indent=2))
    else:
        for a in walked:
            print(f"after {a}")
        where = ""
        if query.location is not None:
            where = f" {'from' if query.kind == 'pick' else 'at'} {query.location}" + \
                (f" ({query.region})" if query.region is not None else "")
        for r in answers:
            verdict = "feasible" if r.feasible else "infeasible"
            extra = f", culprits: {', '.join(r.culprits)}" if r.culprits else ""
            prob = f", p={r.probability:.3f}" if r.probability is not None else ""
            wp = f", {len(r.trajectory)} waypoints" if r.trajectory else ""
            print(f"{action} [{query.kind} {query.body} {query.direction}{where}] {r.checker}: {verdict}"
                  f"{prob}{extra}{wp} ({r.time * 1000:.0f} ms){' - ' + r.reason if r.reason else ''}")
    return 0 if final.feasible else 1


def _walk_before(problem, pipeline, before: list, held: str | None, action):
    """The steps before the asked one, refined from the initial state: (steps, atoms, state), or the
    line that says which step the refiner refused. With held, a pick of that body comes first (the
    first applicable one the refiner accepts, in the asked step's grasp direction when there is one)."""
    from tampkit.tamp.walk import picks_of, walk

    steps = []
    if held is not None:
        direction = problem.interface.describe(action)[2]
        picks = picks_of(problem, held, problem.task.init)
        picks.sort(key=lambda a: problem.interface.describe(a)[2] != direction)
        if not picks:
            raise InputError(f"no pick of {held!r} is applicable in the initial state", source="--held")
        refused = None
        for pick in picks:
            w = walk(problem, pipeline, [pick, *before])
            if w.failed is None or w.failed[0] is not pick:
                break
            refused = w.failed
        else:
            a, r = refused  # type: ignore[misc]
            return f"--held {held}: no pick of it is feasible ({len(picks)} tried; the last, {a}: {r.reason})"
    else:
        w = walk(problem, pipeline, before)
    steps = [a for a, _, _ in w.steps]
    if w.failed is not None:
        a, r = w.failed
        return (f"{a} (a step before {action}) [{r.checker}]: infeasible{' - ' + r.reason if r.reason else ''}; "
                f"{action} was not asked")
    return steps, w.atoms, w.state


def _size_option(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
        if w < 16 or h < 16 or w > 4096 or h > 4096:
            raise ValueError
    except ValueError:
        raise InputError(f"expected WIDTHxHEIGHT (16 to 4096 pixels), got {text!r}", source="--size") from None
    return w, h


def _document_bounds(opts: dict) -> tuple[float, int]:
    """--time-limit and --max-waypoints of `replay` and `view` (their defaults: tampkit.world.replay)."""
    from tampkit.world.replay import MAX_WAYPOINTS, TIME_LIMIT

    limit, most = TIME_LIMIT, MAX_WAYPOINTS
    if "time-limit" in opts:
        try:
            limit = float(str(opts["time-limit"]))
            if not (math.isfinite(limit) and limit > 0):
                raise ValueError
        except ValueError:
            raise InputError(f"expected a positive number of seconds, got {brief(opts['time-limit'])}",
                             source="--time-limit") from None
    if "max-waypoints" in opts:
        try:
            most = int(str(opts["max-waypoints"]))
            if most < 1:
                raise ValueError
        except ValueError:
            raise InputError(f"expected a positive integer, got {brief(opts['max-waypoints'])}",
                             source="--max-waypoints") from None
    return limit, most


def _time_limit_note(exc: BaseException, limit: float) -> str:
    phase = getattr(exc, "phase", None) or "reading the plan document"
    return f"time limit ({limit:g} s) reached while {phase} (--time-limit SECONDS gives it longer)"


def cmd_replay(argv: list[str]) -> int:
    """tampkit replay PLAN.json [--gif OUT] [--size WxH] [--fps N] [--gui] [--quiet] [--time-limit S]."""
    pos, opts, _ = _split(argv, COMMANDS["replay"])
    from tampkit.core import limits
    from tampkit.world.replay import check_plan_document, open_plan_document, render_gif, show_gui

    if len(pos) != 1:
        raise InputError(f"usage: tampkit {COMMANDS['replay'].synopsis}", source="command line")
    time_limit, max_waypoints = _document_bounds(opts)
    kwargs = {}
    if "size" in opts:
        kwargs["size"] = _size_option(str(opts["size"]))
    if "fps" in opts:
        try:
            kwargs["fps"] = int(str(opts["fps"]))
            if not 1 <= kwargs["fps"] <= 100:
                raise ValueError
        except ValueError:
            raise InputError(f"expected frames per second from 1 to 100, got {opts['fps']!r}",
                             source="--fps") from None
    if ("size" in opts or "fps" in opts) and "gif" not in opts:
        raise InputError("--size and --fps set the animation: give --gif OUT.gif too", source="command line")
    if "gif" in opts:
        _output_path(str(opts["gif"]), "--gif")
    # the limit counts from the command's start, as a solve's does; the GUI window is the user's
    try:
        with limits.solving(limits.Deadline(time_limit, start=_STARTED)):
            limits.mark("reading the plan document")
            doc = open_plan_document(pos[0], max_waypoints=max_waypoints)
            problems = check_plan_document(doc, source=pos[0])
            out = None
            if "gif" in opts:
                limits.mark("rendering the animation")
                out = render_gif(doc, str(opts["gif"]), **kwargs)
    except (limits.LimitReached, limits.TimeLimitOverrun) as exc:
        print(f"{pos[0]}: the replay did not finish: {_time_limit_note(exc, time_limit)}")
        return 1
    if problems:
        print(f"{pos[0]}: the dense replay found {len(problems)} problem(s):")
        for p in problems[:20]:
            print(f"  - {p}")
    elif not opts.get("quiet"):
        print(f"{pos[0]}: {len(doc['plan'])} steps replay collision-free, every released body supported")
    if out is not None and not opts.get("quiet"):
        print(f"animation: {out}")
    if opts.get("gui"):
        show_gui(doc)
    return 1 if problems else 0


def cmd_view(argv: list[str]) -> int:
    """tampkit view PLAN.json [--port N] [--host H] [--time-limit S]: the plan as a 3-D page in a browser."""
    pos, opts, _ = _split(argv, COMMANDS["view"])
    from tampkit.core import limits
    from tampkit.world.replay import open_plan_document
    from tampkit.world.viewer import PlanViewer, build_timeline, check_listen, serve

    if len(pos) != 1:
        raise InputError(f"usage: tampkit {COMMANDS['view'].synopsis}", source="command line")
    port = 8080
    if "port" in opts:
        try:
            port = int(str(opts["port"]))
            if not 0 <= port <= 65535:
                raise ValueError
        except ValueError:
            raise InputError(f"expected a port number from 0 to 65535, got {brief(opts['port'])}",
                             source="--port") from None
    time_limit, max_waypoints = _document_bounds(opts)
    host = str(opts.get("host", "127.0.0.1"))
    check_listen(host, port)           # before the document: a wrong address is known in a moment
    try:
        with limits.solving(limits.Deadline(time_limit, start=_STARTED)):
            limits.mark("reading the plan document")
            doc = open_plan_document(pos[0], max_waypoints=max_waypoints)
            viewer = PlanViewer(doc, host, port, Path(pos[0]).name, timeline=build_timeline(doc))
    except (limits.LimitReached, limits.TimeLimitOverrun) as exc:
        print(f"{pos[0]}: the viewer did not start: {_time_limit_note(exc, time_limit)}")
        return 1
    serve(doc, viewer=viewer)
    return 0


def cmd_plugins(argv: list[str]) -> int:
    """tampkit plugins: every registered name, the distribution that registered it, and its settings."""
    _split(argv, COMMANDS["plugins"])
    from tampkit.config import group_options
    from tampkit.plugins.manager import KINDS, registry

    reg = registry()
    width = 100
    for kind in KINDS:
        table = getattr(reg, kind)
        print(f"{kind}:")
        for name in sorted(table):
            r = table[name]
            desc = getattr(r.spec, "description", "") or ""
            tag = ""
            if kind == "checkers":
                tag = "[refines] " if r.spec.refines else "[screen] "
            if kind == "domains":
                tag = "[scene] " if r.spec.scene else "[symbolic] "
            print(f"  {name}  ({r.distribution}) {tag}".rstrip())
            text = desc
            if text.strip():
                print(textwrap.fill(text, width, initial_indent="      ", subsequent_indent="      ",
                                    break_on_hyphens=False, break_long_words=False))
            defaults = dict(getattr(r.spec, "defaults", {}) or {})
            if defaults and kind in ("checkers", "strategies", "locations"):
                prefix = {"checkers": f"checkers.{name}.", "strategies": "strategy.",
                          "locations": f"locations.{name}."}[kind]
                items = [f"{prefix}{k}={_show(v)}" for k, v in defaults.items()]
                print(textwrap.fill("settings: " + "  ".join(items), width, initial_indent="      ",
                                    subsequent_indent="        ", break_on_hyphens=False, break_long_words=False))
    print("experiment configs (+experiment=NAME, conf/experiment/):")
    for name in group_options("experiment", reg):
        print(f"  {name}")
    if reg.broken:
        print("broken plugins (left out; every command that needs none of their names still works):")
        for b in reg.broken.values():
            print(f"  {b.plugin}  ({b.distribution}) [broken]")
            print(textwrap.fill(b.error, width, initial_indent="      ", subsequent_indent="      ",
                                break_on_hyphens=False, break_long_words=False))
    return 0


def _show(value) -> str:
    """A default as it is written on the command line."""
    if value is None:
        return "null"
    if value == "":
        return "''"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_show(v) for v in value) + "]"
    return str(value)


def cmd_run(argv: list[str]) -> int:
    """tampkit run [SETTINGS]: Hydra main over conf/config.yaml."""
    if any(a in ("-h", "--help") for a in argv):
        raise _Help()
    from tampkit.hydra_run import main_with_hydra

    return main_with_hydra(argv)


def cmd_report(argv: list[str]) -> int:
    """tampkit report RUN_DIR."""
    pos, _, _ = _split(argv, COMMANDS["report"])
    from tampkit.experiments.report import rebuild_run
    from tampkit.plugins.manager import registry

    if len(pos) != 1:
        raise InputError(f"usage: tampkit {COMMANDS['report'].synopsis}", source="command line")
    for p in rebuild_run(pos[0], registry()):
        print(p)
    return 0


def cmd_dataset(argv: list[str]) -> int:
    """tampkit dataset info|verify|show DIR ..."""
    if argv and argv[0] in ("-h", "--help"):
        raise _Help()
    from tampkit.feasibility import dataset as ds

    sub = argv[0] if argv else ""
    if sub not in ("info", "verify", "show"):
        raise InputError(f"usage: tampkit {COMMANDS['dataset'].synopsis}", source="command line")
    pos, opts, _ = _split(argv[1:], COMMANDS["dataset"])
    if sub != "show" and opts:
        raise InputError(f"--{next(iter(opts))} is an option of `tampkit dataset show`", source="command line")
    if sub in ("info", "verify"):
        if len(pos) != 1:
            raise InputError(f"usage: tampkit dataset {sub} DIR", source="command line")
        if sub == "info":
            print(ds.info_text(pos[0]))
            return 0
        problems = ds.verify(pos[0])
        if problems:
            for p in problems:
                _err(p)
            _err(f"{pos[0]}: {len(problems)} problem(s)")
            return 2
        m = ds.read_manifest(pos[0])
        print(f"{pos[0]}: {m['size']} scenes in {len(m['shards'])} shards verified (checksums, arrays, labels)")
        return 0
    if len(pos) != 2:
        raise InputError("usage: tampkit dataset show DIR INDEX [--png OUT.png] [--pack OUT_DIR [--overwrite]]",
                         source="command line")
    return _dataset_show(pos[0], pos[1], opts)


PACK_FILES = ("domain.pddl", "problem.pddl", "scene.yaml", "README.md")


def _pack_folder(value: str, dataset: str, overwrite: bool) -> Path:
    """The --pack folder, refused before any work: an existing pack is replaced only with --overwrite,
    and never a folder that holds anything else, the dataset's own folder, or a file."""
    p = Path(value)
    where = f"--pack {value}"
    data = Path(dataset).resolve()
    if p.resolve() == data or data in p.resolve().parents:
        raise InputError(f"is inside the dataset's folder {dataset}; give a folder outside it", source=where)
    if p.exists() and not p.is_dir():
        raise InputError("is a file, not a folder", source=where)
    if p.is_dir() and any(p.iterdir()):
        others = sorted(q.name for q in p.iterdir() if q.name not in PACK_FILES)
        if others:
            raise InputError(f"exists and holds other files ({', '.join(others[:3])}); give a new folder",
                             source=where)
        if not overwrite:
            raise InputError("holds a pack already; give a new folder, or --overwrite to replace it", source=where)
    from tampkit.io import check_can_create

    check_can_create(p / "probe", where)      # the pack folder itself, or the nearest folder above it
    return p


def _dataset_show(folder: str, index_text: str, opts: dict) -> int:
    from tampkit.feasibility import dataset as ds
    from tampkit.feasibility.labels import FAILURE_TEXT, FAILURES
    from tampkit.world.scene import DIRECTIONS

    if "png" in opts:
        _output_path(str(opts["png"]), "--png")
    if "pack" in opts:
        _pack_folder(str(opts["pack"]), folder, bool(opts.get("overwrite")))
    elif opts.get("overwrite"):
        raise InputError("--overwrite is an option of --pack", source="command line")
    data = ds.FeasibilityDataset.open(folder)
    try:
        index = int(index_text)
        if not 0 <= index < len(data):
            raise ValueError
    except ValueError:
        raise InputError(f"expected a scene index from 0 to {len(data) - 1}, got {index_text!r}",
                         source="INDEX") from None
    a = data.arrays
    scene = data.scene(index)
    seed = int(a["seed"][index])
    print(f"scene {index} of {folder} (motion checker seed {seed}):")
    for b in scene.bodies:
        size = " x ".join(f"{2 * v:.3f}" for v in b.half_extents)
        pos = ", ".join(f"{v:.3f}" for v in b.pose.position)
        print(f"  {b.name:11s} {size} m at ({pos})")
    for k, d in enumerate(DIRECTIONS):
        ok = bool(a["feasible"][index, k])
        print(f"  pick {d}: {'feasible' if ok else 'infeasible: ' + FAILURE_TEXT[FAILURES[a['failure'][index, k]]]}")
    if "png" in opts:
        from tampkit.feasibility.plots import sample_figure

        out = sample_figure(a["boxes"][index], a["roles"][index], a["feasible"][index], a["failure"][index],
                            scene.robot.base_pose, f"{folder}: scene {index}", str(opts["png"]))
        print(f"figure: {out}")
    if "pack" in opts:
        from tampkit.feasibility.export import export_pack

        out = export_pack(scene, str(opts["pack"]), seed=seed, index=index, source=folder,
                          feasible=a["feasible"][index], failure=a["failure"][index])
        print(f"domain pack: {out} (its README.md has the commands that reproduce the labels)")
    return 0




def cmd_export(argv: list[str]) -> int:
    """tampkit export DOMAIN DIR: copy a registered domain pack into a new folder, to edit it."""
    import shutil
    import tempfile

    from tampkit.plugins.manager import registry

    pos, _, _ = _split(argv, COMMANDS["export"])
    if len(pos) != 2:
        raise InputError(f"usage: tampkit {COMMANDS['export'].synopsis}", source="command line")
    spec = registry().get("domains", pos[0], key="DOMAIN")
    out = Path(pos[1])
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise InputError("exists and is not an empty folder; give a new folder", source=str(out))
    files = [Path(spec.domain), Path(spec.problem), *([Path(spec.scene)] if spec.scene else [])]
    # the pack's other problems and its README come along; nothing else of the folder does
    folder = Path(spec.domain).parent
    files += [f for f in sorted(folder.glob("*.pddl")) + sorted(folder.glob("README.md")) if f not in files]
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=str(out.parent)))
    except OSError as exc:
        raise InputError(f"cannot make this folder ({exc.strerror or exc})", source=str(out)) from None
    # mkdtemp makes 0700 and the installed files may be read-only: the pack is the user's to edit,
    # so it gets the modes of any folder and file they make (under their umask)
    mask = os.umask(0)
    os.umask(mask)
    try:
        for f in files:
            shutil.copyfile(f, tmp / f.name)
            os.chmod(tmp / f.name, 0o666 & ~mask)
        os.chmod(tmp, 0o777 & ~mask)
        if out.exists():
            out.rmdir()
        tmp.rename(out)                     # all or nothing: never a half-copied pack
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):        # a full disk, a folder made meanwhile
            raise InputError(f"cannot write the pack here ({exc.strerror or exc})", source=str(out)) from None
        raise
    print(f"{out}/: {', '.join(sorted(f.name for f in files))} (tampkit solve {out}/)")
    return 0


def cmd_help(argv: list[str]) -> int:
    """tampkit help [COMMAND]."""
    if not argv:
        print(usage())
        return 0
    if argv[0] in ("-h", "--help"):
        raise _Help()
    cmd = COMMANDS.get(argv[0])
    if cmd is None:
        raise InputError(f"unknown command {argv[0]!r} (commands: {', '.join(COMMANDS)})", source="command line")
    print(command_help(cmd))
    return 0


_COMMAND_LIST = [
    Command("solve", "solve DOMAIN [PROBLEM] [--scene SCENE] [--json OUT.json] [--quiet] [SETTINGS...]",
            "solve one problem: a registered domain, a pack folder, or PDDL files",
            "Solve one problem with the configured strategy and feasibility pipeline; print the plan (every step "
            "checked symbolically and geometrically) and statistics. " + _DOMAIN_HELP,
            (Option("scene", "SCENE.yaml", "the scene file (geometry and its bindings to the PDDL)"),
             Option("json", "OUT.json", "write the plan document (docs/plan-document.md), atomically"),
             Option("quiet", None, "print one line: solved (in how long) or why there is no plan; and the plan document's path")),
            ("tampkit solve unpack resolution=0.1 --json plan.json",
             "tampkit solve path/to/my_pack/ feasibility=nfc",
             "tampkit solve my/domain.pddl my/problem.pddl --scene my/scene.yaml",
             "tampkit solve blocksworld p03"),
            overrides=True, run=cmd_solve),
    Command("check", 'check DOMAIN [PROBLEM] "(ACTION ARGS...)"... [--held BODY] [--scene SCENE] [--json] [SETTINGS...]',
            "ask the feasibility pipeline about one action (in the initial state, or after others)",
            "Ask the feasibility pipeline (screens, then the refiner) about one ground action and print each "
            "checker's answer; exit 0 feasible, 1 infeasible. The action is asked in the initial state; given "
            "several actions, the last is asked after the ones before it, each refined first (so a place can be "
            "asked after its pick); --held BODY first picks BODY up (the first applicable pick the refiner "
            "accepts). " + _DOMAIN_HELP,
            (Option("scene", "SCENE.yaml", "the scene file"),
             Option("problem", "PROBLEM.pddl", "the problem file (also accepted as a positional argument)"),
             Option("held", "BODY", "ask with BODY in hand: a pick of it is refined first"),
             Option("json", None, "print the query (kind, body, direction, location, region, held) and the "
                    "answers as JSON")),
            ('tampkit check unpack "(pick-up red region1_0_-1 pz)" resolution=0.1',
             'tampkit check unpack "(put-down red region2_0_0 pz)" --held red resolution=0.1',
             'tampkit check path/to/my_pack/ "(pick-up box1 table_0_0 px)" feasibility=nfc'),
            overrides=True, run=cmd_check),
    Command("run", "run [SETTINGS...] [-m] [+experiment=NAME]",
            "compose the settings with Hydra and solve once or run an experiment",
            "Compose conf/config.yaml with Hydra overrides and run one job (a solve) or an experiment "
            "(+experiment=NAME); -m runs a sweep of jobs through any Hydra launcher. domain=NAME takes a "
            "registered domain, domain=PATH a pack folder or a domain file. Outputs go into the Hydra run "
            "directory (hydra.run.dir=DIR moves it). Hydra's own options (--cfg job, --info, --hydra-help) work.",
            (),
            ("tampkit run +experiment=unpack_sweep quick=true",
             "tampkit run domain=path/to/my_pack/ resolution=0.05",
             "tampkit run -m seed=0,1,2 hydra/launcher=joblib"),
            overrides=True, run=cmd_run),
    Command("replay", "replay PLAN.json [--gif OUT.gif [--size WxH] [--fps N]] [--gui] [--quiet] "
                      "[--time-limit SECONDS] [--max-waypoints N]",
            "re-check a plan document densely; render it as a GIF or in pybullet's window",
            "Validate a plan document against its JSON Schema, check every waypoint against the joint limits and "
            "the 0.25 rad step limit, rebuild its scene in plain pybullet and replay every trajectory densely "
            "(collisions, grasps, support); exit 0 when it is valid, 1 when the replay finds a problem or its "
            "time limit passes, 2 for a document that is malformed, too big, breaks a waypoint limit or holds "
            "no plan.",
            (Option("gif", "OUT.gif", "also render an animated GIF (no display needed), written atomically"),
             Option("size", "WxH", "the GIF's size in pixels (default 320x240)"),
             Option("fps", "N", "the GIF's frames per second (default 20)"),
             Option("gui", None, "replay in pybullet's GUI window (needs a display; remotely, use `tampkit view`)"),
             Option("quiet", None, "print only the problems found"),
             Option("time-limit", "SECONDS", "stop the check (and the GIF) after this long, from the command's "
                                             "start: exit 1 (default 60)"),
             Option("max-waypoints", "N", "refuse a plan of more waypoints than this (default 20000)")),
            ("tampkit replay plan.json", "tampkit replay plan.json --gif plan.gif --size 480x360 --fps 25"),
            run=cmd_replay),
    Command("view", "view PLAN.json [--port N] [--host ADDRESS] [--time-limit SECONDS] [--max-waypoints N]",
            "serve the scene and the plan as an interactive 3-D page (a browser viewer)",
            "Serve the plan document's scene and plan as an interactive 3-D page (viser): a timeline slider, "
            "play/pause, the carried body following the gripper, and the plan steps beside it. Open the printed "
            "address in a browser; on a remote machine forward the port with `ssh -L 8080:localhost:8080 HOST`. "
            "Stop it with Ctrl-C. The document gets the same checks as `tampkit replay` gives it before its dense "
            "replay; a long plan is shown in at most 10000 frames.",
            (Option("port", "N", "the port (default 8080; 0 picks a free one)"),
             Option("host", "ADDRESS", "the address to listen on (default 127.0.0.1: only this machine, "
                                      "or through SSH forwarding)"),
             Option("time-limit", "SECONDS", "the most time preparing the page may take, from the command's "
                                             "start: exit 1 past it (default 60)"),
             Option("max-waypoints", "N", "refuse a plan of more waypoints than this (default 20000)")),
            ("tampkit view plan.json", "tampkit view plan.json --port 8090"),
            run=cmd_view),
    Command("report", "report RUN_DIR", "rebuild an experiment's summary.md and figures from its results.csv",
            "Rebuild summary.md and the figures of an experiment's run directory from its results.csv.",
            (), ("tampkit report outputs/2026-01-01/12-00-00-4242",), run=cmd_report),
    Command("dataset", "dataset info|verify|show DIR [INDEX] [--png OUT.png] [--pack OUT_DIR [--overwrite]]",
            "inspect a feasibility dataset: info, verify, show one sample",
            "info: a feasibility dataset's size, label rates and failure reasons. verify: check every shard "
            "(checksums, arrays, labels); exit 2 on any fault. show DIR INDEX: one sample's labels, its images "
            "as PNG, its scene as a domain pack.",
            (Option("png", "OUT.png", "show: write the sample's figure"),
             Option("pack", "OUT_DIR", "show: write the sample's scene as a domain pack (a new or empty folder)"),
             Option("overwrite", None, "show: replace the pack an earlier --pack wrote into OUT_DIR")),
            ("tampkit dataset info data/train", "tampkit dataset show data/train 0 --pack scene0/"),
            run=cmd_dataset),
    Command("export", "export DOMAIN DIR", "copy a registered domain pack into a new folder, to edit it",
            "Copy a registered domain pack (its domain, problems, scene and README) into a new folder DIR, which "
            "every command then takes as DOMAIN: the way to start a pack of your own from a shipped one.",
            (), ("tampkit export unpack my_pack", "tampkit solve my_pack/"), run=cmd_export),
    Command("plugins", "plugins",
            "list the registered strategies, checkers, placement generators, domains, experiments",
            "List every registered strategy, feasibility checker, placement generator, domain and experiment, the "
            "distribution (package) that registered it, and its settings with their defaults.",
            (), ("tampkit plugins",), run=cmd_plugins),
    Command("help", "help [COMMAND]", "the global usage, or a command's options and examples",
            "Print the list of commands, or one command's help.", (), ("tampkit help solve",), run=cmd_help),
]
COMMANDS: dict[str, Command] = {c.name: c for c in _COMMAND_LIST}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `tampkit` console script."""
    global _STARTED
    _STARTED = time.perf_counter()
    whole_process = argv is None       # the console script or `python -m tampkit`, not an in-process call
    argv = list(sys.argv[1:] if argv is None else argv)
    os.environ.setdefault("HYDRA_FULL_ERROR", "0")
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    if argv[0] in ("--version", "version"):
        from tampkit import __version__

        print(__version__)
        return 0
    cmd = COMMANDS.get(argv[0])
    if cmd is None:
        import difflib

        close = difflib.get_close_matches(argv[0], list(COMMANDS), n=1)
        _err(f"unknown command {argv[0]!r}" + (f" (did you mean {close[0]!r}?)" if close else "") + f"\n{usage()}")
        return 2
    from tampkit import interrupts

    interrupts.install()     # SIGTERM (a scheduler, `kill`) takes Ctrl-C's path: cleanup, exit 130
    code = 130
    try:
        code = _run(cmd, argv[1:])
    except KeyboardInterrupt:         # one that came while the outcome was being reported
        _err("interrupted")
    finally:
        if whole_process:
            # the command is done and its status decided. Python resets its own handlers to the
            # default as the interpreter shuts down, so a SIGTERM in the last moments would
            # otherwise kill the process (status 143) after the work succeeded
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
    if whole_process:
        _exit(code)
    return code


def _exit(code: int) -> None:
    """End the process now that its outcome is out, without the interpreter's teardown.

    The teardown frees every object one by one; after a large problem (a PDDL file of 20,000
    objects) that takes seconds after the answer, past the time limit. The operating system takes
    the memory back at once. What a normal exit does for others still happens first: other
    threads are waited for, atexit functions run (logging, multiprocessing, temporary folders),
    and the standard streams are flushed.
    """
    import atexit
    import threading

    # what Python's own exit does first: the threading module's exit hooks (which stop
    # concurrent.futures and loky executors), then waiting for the other non-daemon threads
    shutdown = getattr(threading, "_shutdown", None)
    if shutdown is not None:
        shutdown()
    else:
        for t in threading.enumerate():
            if t is not threading.current_thread() and not t.daemon:
                t.join()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):     # a reader that left, a closed stream
            pass
    os._exit(code)


def _run(cmd: Command, argv: list[str]) -> int:
    """One command, its exceptions turned into exit statuses (the table in docs/reliability.md)."""
    try:
        return cmd.run(argv)  # type: ignore[misc]
    except _Help:
        print(command_help(cmd))
        return 0
    except (LimitReached, TimeLimitOverrun) as exc:   # a limit cut short work outside a solve (`check`)
        _err(f"no plan within the limits: {exc}")
        return 1
    except TampkitError as exc:      # bad input, or a request this machine cannot serve (no display)
        _err(str(exc))
        return 2
    except KeyboardInterrupt:
        _err("interrupted")
        return 130
    except BrokenPipeError:           # `tampkit solve ... | head`: the reader left; not an error of ours
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as exc:
        if exc.errno not in _STORAGE_ERRORS:
            return internal_error(exc)
        # a full disk or a failing device where nothing names the file (standard output, a
        # library's own write): the environment, not the input, and no traceback
        try:
            _err(f"{exc.filename or 'output'}: cannot write ({exc.strerror or exc})")
        except OSError:
            pass
        return 2
    except Exception as exc:          # noqa: BLE001 - a bug, ours or a plugin's: said so, with its traceback
        return internal_error(exc)


def internal_error(exc: BaseException) -> int:
    """Report an unexpected exception (its traceback, then one line naming it) and return its exit status."""
    import traceback

    try:
        traceback.print_exception(type(exc), exc, exc.__traceback__, file=sys.stderr)
        remote = getattr(exc, "remote_traceback", None)
        if remote:
            print(f"in the child process:\n{remote}", end="" if remote.endswith("\n") else "\n", file=sys.stderr)
        # a plugin's bug names the plugin and its distribution: whom to report it to
        what = str(exc) if isinstance(exc, PluginError) else f"{type(exc).__name__}: {exc}"
        print(f"tampkit: internal error (a bug, please report): {what}", file=sys.stderr)
    except OSError:                   # stderr gone: the status still says it
        pass
    return EXIT_INTERNAL_ERROR


_STORAGE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EFBIG}
