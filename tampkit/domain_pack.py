"""Domain packs: a PDDL domain with its problems and (for TAMP) a scene, loadable by name."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from tampkit.errors import InputError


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
        desc = " ".join(comment).split(". ")[0].rstrip(".")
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
