"""Domain packs: a PDDL domain with its problems and (for TAMP) a scene, loadable by name."""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from tampkit.core.errors import InputError


@dataclass(frozen=True)
class DomainSpec:
    """A registered domain: files by absolute path; scene None for purely symbolic domains."""

    name: str
    domain: str
    problem: str
    scene: str | None = None
    description: str = ""

    @property
    def directory(self) -> Path:
        """The folder of the domain file (problem names are looked up there)."""
        return Path(self.domain).parent


def shipped_domains_root() -> Path:
    """The folder of the domains shipped with tampkit (domains/ in a checkout)."""
    return Path(str(resources.files("tampkit.domains")))


def shipped_domains() -> list[DomainSpec]:
    """Every shipped domain pack: a folder with domain.pddl and a problem (problem.pddl or p01.pddl)."""
    root = shipped_domains_root()
    specs = []
    for dom in sorted(root.rglob("domain.pddl")):
        folder = dom.parent
        problem = folder / "problem.pddl"
        if not problem.is_file():
            problems = sorted(folder.glob("p[0-9]*.pddl"))
            if not problems:
                continue
            problem = problems[0]
        scene = folder / "scene.yaml"
        # the description: the domain file's leading comment, up to its first full stop
        comment = []
        for line in dom.read_text().splitlines():
            if not line.strip().startswith(";"):
                break
            comment.append(line.strip().lstrip(";").strip())
        desc = first_sentence(" ".join(comment))
        specs.append(DomainSpec(folder.name, str(dom), str(problem),
                                str(scene) if scene.is_file() else None, desc))
    return specs


def resolve_problem_file(spec: DomainSpec, problem: str | None) -> str:
    """The problem file: the given path, else one named so beside the domain, else the default."""
    if problem is None or problem == "":
        return spec.problem
    p = Path(problem)
    if p.is_file():
        return str(p.resolve())
    for cand in (spec.directory / problem, spec.directory / f"{problem}.pddl"):
        if cand.is_file():
            return str(cand)
    raise InputError("problem file not found (also looked beside the domain, in "
                     f"{spec.directory})", source=problem)


def first_sentence(text: str) -> str:
    """The first sentence of text; a full stop after a short word ("Fig. 1", "e.g.") does not end it."""
    return re.split(r"(?<=[a-z]{3})\.\s", text.strip(), maxsplit=1)[0].rstrip(".").strip()


def pddl_domain_name(domain_file: str | Path) -> str:
    """The name a domain file gives itself in `(define (domain NAME)`; "" if it cannot be read."""
    try:
        text = Path(domain_file).read_text()
    except (OSError, UnicodeDecodeError):
        return ""
    m = re.search(r"\(\s*define\s*\(\s*domain\s+([^\s()]+)", re.sub(r";[^\n]*", "", text), re.I)
    return m.group(1) if m else ""


@dataclass(frozen=True)
class PackFiles:
    """A problem given as files: a pack folder, or a domain file with a problem file and an optional scene."""

    name: str
    domain: str
    problem: str
    scene: str | None


def looks_like_path(value: str) -> bool:
    """Whether a DOMAIN argument names files rather than a registered domain."""
    return "/" in value or value.endswith(".pddl") or value in (".", "..") or Path(value).exists()


def is_registered_name(value: str, registered) -> bool:
    """Whether DOMAIN (or domain=VALUE) means the registered domain of that name.

    A bare registered name always does, even where a file or folder of that name exists in the
    current folder: the same command must not change meaning with the folder it runs in. A name
    with a slash (`./unpack`, `unpack/`) or ending in .pddl is always a path.
    """
    return value in registered and "/" not in value and not value.endswith(".pddl")


def shadow_note(value: str) -> str | None:
    """The note for a registered name that a local file or folder of the same name does not replace."""
    if Path(value).exists():
        kind = "folder" if Path(value).is_dir() else "file"
        return (f"note: {value!r} is the registered domain; the {kind} ./{value} here is not used "
                f"(write ./{value} to use it)")
    return None


def pack_files(domain: str, problem: str | None = None, scene: str | None = None,
               source: str = "DOMAIN") -> PackFiles:
    """The files a DOMAIN path names: a pack folder (domain.pddl, its problem, scene.yaml if present)
    or a domain file (a problem file is then needed; a scene.yaml beside the domain file is used
    unless scene is given). Relative problem and scene names are also looked up in the pack."""
    p = Path(domain)
    if not p.exists():
        raise InputError("no such file or folder", source=f"{source} {domain}")
    folder = p if p.is_dir() else p.parent
    if p.is_dir():
        p = p / "domain.pddl"
        if not p.is_file():
            found = sorted(x.name for x in folder.glob("*.pddl"))
            raise InputError("a pack folder needs a domain.pddl" + (f" (it has {', '.join(found)})" if found else ""),
                             source=f"{source} {domain}")
    if problem is None:
        candidates = [folder / "problem.pddl", *sorted(folder.glob("p[0-9]*.pddl"))]
        chosen = next((c for c in candidates if c.is_file() and c != p), None)
        if chosen is None:
            raise InputError("no problem file: give PROBLEM (a pack folder has problem.pddl or p01.pddl ...)",
                             source=f"{source} {domain}")
        problem_path = chosen
    else:
        problem_path = Path(problem)
        if not problem_path.is_file():
            for cand in (folder / problem, folder / f"{problem}.pddl"):
                if cand.is_file():
                    problem_path = cand
                    break
            else:
                raise InputError(f"problem file not found (also looked in {folder})", source=problem)
    if scene is not None:
        if not Path(scene).is_file():
            raise InputError("scene file not found", source=f"--scene {scene}")
        scene_path: Path | None = Path(scene)
    else:
        beside = folder / "scene.yaml"
        scene_path = beside if beside.is_file() else None
        if scene_path is None:
            _refuse_a_scene_by_another_name(folder, source=f"{source} {domain}")
    name = folder.resolve().name if p.name == "domain.pddl" else p.stem
    return PackFiles(name, str(p.resolve()), str(problem_path.resolve()),
                     str(scene_path.resolve()) if scene_path is not None else None)


def _refuse_a_scene_by_another_name(folder: Path, source: str) -> None:
    """InputError when a pack has no scene.yaml but a YAML file that looks like a scene.

    Without a scene the problem is solved symbolically: its locations never exist, and the answer
    (say, "relaxed reachability rules the goal out") would hide that the scene was never read.
    A file looks like a scene when it has top-level `robot:` and `bodies:` keys (the first 64 kB).
    """
    found = []
    for f in sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")]):
        try:
            with f.open("rb") as fh:
                head = fh.read(65536).decode("utf-8", "replace")
        except OSError:
            continue
        if re.search(r"(?m)^robot\s*:", head) and re.search(r"(?m)^bodies\s*:", head):
            found.append(f.name)
    if found:
        raise InputError(f"the pack has no scene.yaml, but {', '.join(found)} looks like a scene: rename it "
                         f"scene.yaml, or name it (--scene {folder / found[0]} for solve and check, "
                         f"domain.scene=... for run); without a scene the problem would be solved symbolically",
                         source=source)


def pack_settings(files: PackFiles) -> dict[str, str | None]:
    """The domain.* settings that select these files."""
    return {"name": files.name, "file": files.domain, "problem": files.problem, "scene": files.scene}


def expand_domain_overrides(overrides: list[str], registered=None) -> list[str]:
    """Overrides with `domain=PATH` (a pack folder or a domain file) turned into the domain.* settings
    that name its files, so that `tampkit run` and experiments take custom packs like `solve` does.

    registered: the registered domains' names (default: the shipped ones); such a name stays the
    registered domain (is_registered_name), with a note on stderr when a local path shadows it.
    """
    import sys

    names = set(registered) if registered is not None else {s.name for s in shipped_domains()}
    out: list[str] = []
    for o in overrides:
        key, eq, value = o.partition("=")
        if eq and key == "domain" and is_registered_name(value, names):
            note = shadow_note(value)
            if note is not None:
                print(note, file=sys.stderr)
            out.append(o)
        elif eq and key == "domain" and "," not in value and looks_like_path(value):
            # a scene the user names (domain.scene=PATH) is the pack's, whatever scene.yaml says
            named = next((x.partition("=")[2].strip("'\"") for x in overrides if x.startswith("domain.scene=")), None)
            settings = pack_settings(pack_files(value, scene=named or None, source="domain="))
            out.extend(f"domain.{k}=null" if v is None else f"domain.{k}='{v}'" for k, v in settings.items())
        else:
            out.append(o)
    return out
