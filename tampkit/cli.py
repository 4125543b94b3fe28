"""The `tampkit` command: run, solve, plugins, check, replay, report.

Exit status: 0 solved (or done), 1 no plan within the limits, 2 bad input (a message naming the
file, line or key; no traceback).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from tampkit.errors import InputError, TampkitError

USAGE = """usage: tampkit COMMAND [ARGS...]

commands:
  run [OVERRIDES...]                  compose conf/config.yaml with Hydra overrides and run it;
                                      +experiment=NAME runs an experiment (unpack_sweep, ...); -m multiruns
  solve DOMAIN [PROBLEM] [--scene SCENE] [--json OUT] [OVERRIDES...]
                                      solve one problem; DOMAIN is a registered name or a domain file
  check DOMAIN "(action args)" [--json] [OVERRIDES...]
                                      one feasibility query in the initial state
  replay PLAN.json [--gif OUT.gif] [--gui]
                                      re-check and render a plan document
  report RUN_DIR                      rebuild summary.md and figures from RUN_DIR/results.csv
  dataset info DIR                    a feasibility dataset's size, label rates and failure reasons
  dataset verify DIR                  check every shard (checksums, contents); exit 2 on any fault
  dataset show DIR INDEX [--png OUT.png] [--pack OUT_DIR]
                                      one sample: labels, images as PNG, the scene as a domain pack
  plugins                             list registered strategies, checkers, domains, experiments

overrides: key=value, e.g. resolution=0.02 seed=3 feasibility=motion generalisation=state time_limit=60
"""


class _Help(Exception):
    """Raised by --help inside a command: print the usage and exit 0."""


def _output_path(value: str, option: str) -> Path:
    """An output file's path, refused early if it names a folder (before any long work)."""
    p = Path(value)
    if p.is_dir():
        raise InputError("is a folder; give a file name", source=f"{option} {value}")
    return p


def _err(msg: str) -> None:
    print(f"tampkit: error: {msg}", file=sys.stderr)


def _split(argv: list[str], options: dict[str, bool]) -> tuple[list[str], dict[str, str | bool], list[str]]:
    """Positional arguments, options (name -> takes a value) and overrides, in any order."""
    positional, opts, overrides = [], {}, []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-h", "--help"):
            raise _Help()
        if a.startswith("--"):
            name, eq, val = a[2:].partition("=")
            if name not in options:
                raise InputError(f"unknown option --{name} (options: "
                                 f"{', '.join('--' + o for o in options) or 'none'})", source="command line")
            if options[name]:
                if not eq:
                    i += 1
                    if i >= len(argv):
                        raise InputError(f"--{name} needs a value", source="command line")
                    val = argv[i]
                opts[name] = val
            else:
                opts[name] = True
        elif (a[:1] in "+~" or "=" in a) and not Path(a).exists():
            overrides.append(a)         # key=value, +key=value, ~key
        else:
            positional.append(a)
        i += 1
    return positional, opts, overrides


# ---------------------------------------------------------------------------------------------


def _problem_overrides(domain: str, problem: str | None, scene: str | None):
    """How DOMAIN/PROBLEM/--scene set the domain settings (applied after composition)."""
    from tampkit.plugins.manager import registry

    reg = registry()
    values: dict[str, str | None] = {}
    overrides: list[str] = []
    if domain in reg.domains:
        overrides.append(f"domain={domain}")
    else:
        p = Path(domain)
        if not p.exists():
            raise InputError(f"no registered domain and no file called {domain!r} "
                             f"(domains: {', '.join(sorted(reg.domains))})", source="DOMAIN")
        if p.is_dir():
            folder = p
            p = p / "domain.pddl"
            if not p.is_file():
                raise InputError("folder has no domain.pddl", source=str(domain))
            if problem is None and (folder / "problem.pddl").is_file():
                problem = str(folder / "problem.pddl")      # a pack folder: its own problem
        values["file"] = str(p.resolve())
        values["name"] = p.parent.name if p.name == "domain.pddl" else p.stem
        if problem is None:
            raise InputError("a domain file needs a PROBLEM file", source="PROBLEM")
        scene_beside = p.parent / "scene.yaml"
        if scene is None and scene_beside.is_file():
            values["scene"] = str(scene_beside)
    if problem is not None:
        values["problem"] = problem
    if scene is not None:
        values["scene"] = scene
    return overrides, values


def _compose_for(domain: str, problem: str | None, scene: str | None, overrides: list[str]):
    from tampkit.config import compose
    from tampkit.plugins.manager import registry

    extra, values = _problem_overrides(domain, problem, scene)
    return compose(extra + overrides, registry(), domain=values)


def cmd_solve(argv: list[str]) -> int:
    """tampkit solve DOMAIN [PROBLEM] [--scene S] [--json OUT] [OVERRIDES]."""
    from tampkit.io import write_json
    from tampkit.plugins.manager import registry
    from tampkit.tamp.solve import solve

    pos, opts, overrides = _split(argv, {"json": True, "scene": True, "quiet": False})
    if not pos:
        raise InputError("missing DOMAIN (a registered name or a domain file)", source="command line")
    if len(pos) > 2:
        raise InputError(f"unexpected arguments {pos[2:]}", source="command line")
    if "json" in opts:
        _output_path(str(opts["json"]), "--json")
    cfg = _compose_for(pos[0], pos[1] if len(pos) > 1 else None, opts.get("scene"), overrides)  # type: ignore[arg-type]

    live = sys.stderr.isatty() and not cfg.verbose and not opts.get("quiet")

    def progress(ev: dict) -> None:
        if cfg.verbose:
            print(f"  plan {ev['plans_tried']:4d} (horizon {ev['horizon']}): {ev['failed']} infeasible: "
                  f"{ev['reason']}", file=sys.stderr)
        elif live:
            print(f"\r  plans tried {ev['plans_tried']}, horizon {ev['horizon']}, solver calls "
                  f"{ev['solver_calls']} ... ", end="", file=sys.stderr, flush=True)

    result = solve(cfg, registry(), progress)
    if live:
        print("\r\033[K", end="", file=sys.stderr, flush=True)
    if not opts.get("quiet"):
        print(result.text())
    if "json" in opts:
        path = write_json(str(opts["json"]), result.document())
        print(f"plan document: {path}")
    return 0 if result.solved else 1


def cmd_check(argv: list[str]) -> int:
    """tampkit check DOMAIN "(action args)" [--json] [OVERRIDES]: one query in the initial state."""
    import json

    from tampkit.plugins.manager import registry
    from tampkit.tamp.pipeline import build_pipeline
    from tampkit.tamp.solve import load
    from tampkit.config import plain

    pos, opts, overrides = _split(argv, {"json": False, "scene": True, "problem": True})
    if len(pos) != 2:
        raise InputError('usage: tampkit check DOMAIN "(action arg ...)"', source="command line")
    cfg = _compose_for(pos[0], opts.get("problem"), opts.get("scene"), overrides)  # type: ignore[arg-type]
    problem = load(cfg, registry())
    if problem.interface is None:
        raise InputError(f"domain {problem.name!r} has no scene: nothing geometric to check", source="DOMAIN")
    try:
        action = problem.task.action(pos[1])
    except KeyError:
        raise InputError(f"no ground action {pos[1]} (pruned as unreachable, or misspelt; "
                         f"e.g. {problem.task.actions[0] if problem.task.actions else 'none'})",
                         source="ACTION") from None
    iface = problem.interface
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
        rejected = pipeline.screen(query)
        answers = [rejected] if rejected is not None else []
        if rejected is None:
            answers.append(pipeline.refine(query))
    finally:
        pipeline.close()
    final = answers[-1]
    if opts.get("json"):
        print(json.dumps({"action": str(action), "kind": query.kind, "body": query.body,
                          "direction": query.direction, "feasible": final.feasible,
                          "answers": [{"checker": r.checker, "feasible": r.feasible, "probability": r.probability,
                                       "culprits": list(r.culprits), "reason": r.reason, "time": r.time,
                                       "waypoints": len(r.trajectory or [])} for r in answers]}, indent=2))
    else:
        for r in answers:
            verdict = "feasible" if r.feasible else "infeasible"
            extra = f", culprits: {', '.join(r.culprits)}" if r.culprits else ""
            prob = f", p={r.probability:.3f}" if r.probability is not None else ""
            wp = f", {len(r.trajectory)} waypoints" if r.trajectory else ""
            print(f"{action} [{query.kind} {query.body} {query.direction}] {r.checker}: {verdict}"
                  f"{prob}{extra}{wp} ({r.time * 1000:.0f} ms){' - ' + r.reason if r.reason else ''}")
    return 0 if final.feasible else 1


def cmd_replay(argv: list[str]) -> int:
    """tampkit replay PLAN.json [--gif OUT] [--gui]: dense collision and rest check, optional animation."""
    from tampkit.world.replay import check_plan_document, load_plan_document, render_gif, show_gui

    pos, opts, overrides = _split(argv, {"gif": True, "gui": False, "size": True, "fps": True})
    if len(pos) != 1:
        raise InputError("usage: tampkit replay PLAN.json [--gif OUT.gif] [--size WxH] [--fps N] [--gui]",
                         source="command line")
    if overrides:
        raise InputError(f"replay takes no overrides (got {' '.join(overrides)})", source="command line")
    kwargs = {}
    if "size" in opts:
        try:
            w, h = (int(v) for v in str(opts["size"]).lower().split("x"))
            if w < 16 or h < 16 or w > 4096 or h > 4096:
                raise ValueError
        except ValueError:
            raise InputError(f"expected WIDTHxHEIGHT (16 to 4096 pixels), got {opts['size']!r}",
                             source="--size") from None
        kwargs["size"] = (w, h)
    if "fps" in opts:
        try:
            kwargs["fps"] = int(str(opts["fps"]))
            if not 1 <= kwargs["fps"] <= 100:
                raise ValueError
        except ValueError:
            raise InputError(f"expected frames per second from 1 to 100, got {opts['fps']!r}",
                             source="--fps") from None
    if "gif" in opts:
        _output_path(str(opts["gif"]), "--gif")
    doc = load_plan_document(pos[0])
    problems = check_plan_document(doc)
    if problems:
        print(f"{pos[0]}: the dense replay found {len(problems)} problem(s):")
        for p in problems[:20]:
            print(f"  - {p}")
    else:
        print(f"{pos[0]}: {len(doc.get('plan', []))} steps replay collision-free, every released body supported")
    if "gif" in opts:
        out = render_gif(doc, str(opts["gif"]), **kwargs)
        print(f"animation: {out}")
    if opts.get("gui"):
        show_gui(doc)
    return 1 if problems else 0


def cmd_plugins(argv: list[str]) -> int:
    """tampkit plugins: every registered name and the distribution that registered it."""
    from tampkit.plugins.manager import KINDS, registry

    reg = registry()
    for kind in KINDS:
        table = getattr(reg, kind)
        print(f"{kind}:")
        for name in sorted(table):
            r = table[name]
            desc = getattr(r.spec, "description", "") or ""
            extra = ""
            if kind == "checkers":
                extra = " [refines]" if r.spec.refines else " [screen]"
            if kind == "domains":
                extra = " [scene]" if r.spec.scene else " [symbolic]"
            print(f"  {name:18s} {r.distribution:12s}{extra} {desc[:80]}")
    from tampkit.config import group_options

    print("experiment configs (+experiment=NAME, conf/experiment/):")
    for name in group_options("experiment", reg):
        print(f"  {name}")
    return 0


def cmd_run(argv: list[str]) -> int:
    """tampkit run [OVERRIDES]: Hydra main over conf/config.yaml."""
    from tampkit.experiments.runner import main_with_hydra

    return main_with_hydra(argv)


def cmd_report(argv: list[str]) -> int:
    """tampkit report RUN_DIR."""
    from tampkit.experiments.report import rebuild

    if len(argv) != 1:
        raise InputError("usage: tampkit report RUN_DIR", source="command line")
    written = rebuild(argv[0])
    for p in written:
        print(p)
    return 0


def cmd_dataset(argv: list[str]) -> int:
    """tampkit dataset info|verify|show DIR ..."""
    from tampkit.feasibility import dataset as ds

    sub = argv[0] if argv else ""
    if sub not in ("info", "verify", "show"):
        raise InputError("usage: tampkit dataset info|verify|show DIR [INDEX --png OUT.png --pack OUT_DIR]",
                         source="command line")
    pos, opts, overrides = _split(argv[1:], {"png": True, "pack": True} if sub == "show" else {})
    if overrides:
        raise InputError(f"dataset {sub} takes no overrides (got {' '.join(overrides)})", source="command line")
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
        raise InputError("usage: tampkit dataset show DIR INDEX [--png OUT.png] [--pack OUT_DIR]",
                         source="command line")
    return _dataset_show(pos[0], pos[1], opts)


def _dataset_show(folder: str, index_text: str, opts: dict) -> int:
    from tampkit.feasibility import dataset as ds
    from tampkit.feasibility.labels import FAILURE_TEXT, FAILURES
    from tampkit.world.scene import DIRECTIONS

    if "png" in opts:
        _output_path(str(opts["png"]), "--png")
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


COMMANDS = {"run": cmd_run, "solve": cmd_solve, "check": cmd_check, "replay": cmd_replay,
            "report": cmd_report, "plugins": cmd_plugins, "dataset": cmd_dataset}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `tampkit` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    os.environ.setdefault("HYDRA_FULL_ERROR", "0")
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(USAGE)
        return 0 if argv else 2
    if argv[0] in ("--version", "version"):
        from tampkit import __version__

        print(__version__)
        return 0
    cmd = COMMANDS.get(argv[0])
    if cmd is None:
        _err(f"unknown command {argv[0]!r}\n{USAGE}")
        return 2
    try:
        return cmd(argv[1:])
    except _Help:
        print(USAGE)
        return 0
    except TampkitError as exc:      # bad input, or a request this machine cannot serve (no display)
        _err(str(exc))
        return 2
    except KeyboardInterrupt:
        _err("interrupted")
        return 130
