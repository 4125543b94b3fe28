"""The user guide: runnable blocks run, generated pages are current, links stay inside the repository."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md")) + [ROOT / "README.md"]
FENCE = re.compile(r"^```([^\n]*)\n(.*?)^```", re.S | re.M)


def runnable_blocks(language: str = "bash") -> list[tuple[str, int, str]]:
    """(page, line, script) of every block fenced as ```bash runnable (or ```python runnable)."""
    out = []
    for page in PAGES:
        text = page.read_text()
        for m in FENCE.finditer(text):
            if m.group(1).split() == [language, "runnable"]:
                out.append((page.name, text[:m.start()].count("\n") + 1, m.group(2)))
    return out


def test_there_are_runnable_blocks():
    pages = {p for p, _, _ in runnable_blocks()}
    assert {"getting-started.md", "writing-a-checker.md", "writing-a-strategy.md", "plan-document.md"} <= pages


def test_there_are_runnable_python_blocks():
    assert {"python-api.md", "writing-a-strategy.md"} <= {p for p, _, _ in runnable_blocks("python")}


def _pages_with_blocks() -> list[str]:
    return sorted({p for p, _, _ in runnable_blocks() + runnable_blocks("python")})


@pytest.mark.parametrize("page", _pages_with_blocks())
def test_runnable_blocks_top_to_bottom(tmp_path, page):
    """A page's blocks, in order, with bash -e in one scratch folder holding the checkout's domains/
    and examples/: a reader who follows the page from the top gets exit 0 from every block."""
    os.symlink(ROOT / "domains", tmp_path / "domains")
    shutil.copytree(ROOT / "examples", tmp_path / "examples",
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env.pop("PYTHONPATH", None)
    # a page's Python blocks run as one program, after its shell blocks: a later block uses what an
    # earlier one defined, as a reader who pastes them into one session does
    scripts = [(line, ["bash", "-euo", "pipefail", "-c", script])
               for _, line, script in (b for b in runnable_blocks() if b[0] == page)]
    python = [(line, script) for p, line, script in runnable_blocks("python") if p == page]
    if python:
        scripts.append((python[0][0], [sys.executable, "-c", "\n".join(script for _, script in python)]))
    for line, command in scripts:
        r = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, f"{page}:{line}: exit {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
        assert "Traceback" not in r.stderr, f"{page}:{line}\n{r.stderr[-3000:]}"


def test_generated_references_are_current():
    from tampkit.plugins.manager import registry
    from tampkit.reference import pages

    for name, text in pages(registry()).items():
        assert (DOCS / name).read_text() == text, f"docs/{name} is stale: run `python -m tampkit.reference`"


def test_configuration_reference_lists_every_key():
    from tampkit.config import known_keys
    from tampkit.plugins.manager import registry

    text = (DOCS / "configuration.md").read_text()
    reg = registry()
    sections = {f"checkers.{n}" for n in reg.checkers} | {f"locations.{n}" for n in reg.locations}
    missing = [k for k in known_keys(reg) if k not in sections and f"`{k}`" not in text]
    assert not missing, missing


def test_cli_reference_lists_every_option():
    from tampkit.cli import COMMANDS

    text = (DOCS / "cli.md").read_text()
    for c in COMMANDS.values():
        assert f"## `tampkit {c.name}`" in text
        for o in c.options:
            assert f"`--{o.name}" in text, (c.name, o.name)


def test_links_stay_inside_the_repository():
    for page in PAGES:
        text = page.read_text()
        assert "../shared" not in text and "design.md" not in text, page
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+://", target) or target.startswith("#"):
                continue
            path = (page.parent / target.split("#")[0]).resolve()
            assert path.exists(), f"{page.name}: broken link {target}"
            assert ROOT in path.parents or path == ROOT, f"{page.name}: {target} leaves the repository"


def test_the_guide_is_linked_from_the_readme():
    readme = (ROOT / "README.md").read_text()
    assert "docs/README.md" in readme
    index = (DOCS / "README.md").read_text()
    for page in DOCS.glob("*.md"):
        if page.name != "README.md":
            assert f"({page.name}" in index, f"docs/README.md does not link {page.name}"


def test_code_in_the_guides_is_the_tested_example():
    checker = (ROOT / "examples/tampkit-checker-example/tampkit_tall_neighbours/__init__.py").read_text().rstrip()
    assert checker in (DOCS / "writing-a-checker.md").read_text()
    strategy = (ROOT / "examples/tampkit-strategy-example/tampkit_bfs/__init__.py").read_text().rstrip()
    assert strategy in (DOCS / "writing-a-strategy.md").read_text()
    refiner = (ROOT / "examples/keep_out_refiner/keep_out.py").read_text().rstrip()
    assert refiner in (DOCS / "writing-a-checker.md").read_text()
    screen = (ROOT / "examples/keep_out_regions/tampkit_keep_out_regions/__init__.py").read_text().rstrip()
    assert screen in (DOCS / "writing-a-checker.md").read_text()


def test_plan_document_page_names_every_schema_field():
    from tampkit.world.replay import plan_document_schema

    text = (DOCS / "plan-document.md").read_text()
    schema = plan_document_schema()

    def walk(node, prefix):
        for key, sub in node.get("properties", {}).items():
            yield prefix + key
            items = sub.get("items") if isinstance(sub.get("items"), dict) else None
            if "properties" in sub:
                yield from walk(sub, prefix + key + ".")
            elif items and "properties" in items:
                yield from walk(items, prefix + key + "[i].")

    missing = [k for k in walk(schema, "") if k.split(".")[-1] not in text]
    assert not missing, missing
    assert json.loads((ROOT / "tampkit/world/plan_document.schema.json").read_text())["title"]


def test_the_training_defaults_in_learned_md_are_what_the_experiments_use():
    """docs/learned.md's table of train.* settings against the composed train_nfc and train_dvh."""
    from omegaconf import OmegaConf

    from tampkit import config
    from tampkit.plugins.manager import registry

    composed = {e: OmegaConf.to_container(config.compose([f"+experiment={e}"], registry()).train)
                for e in ("train_nfc", "train_dvh")}
    rows = re.findall(r"^\| `(train\.[^|]+)` \| ([^|]+) \| ([^|]+) \|", (DOCS / "learned.md").read_text(), re.M)
    checked = 0
    for keys, nfc, dvh in rows:
        names = [k.strip("` ").removeprefix("train.") for k in keys.split(",")]
        for experiment, text in (("train_nfc", nfc), ("train_dvh", dvh)):
            values = [v.strip() for v in text.split(",")] if len(names) > 1 else [text.strip()]
            for name, value in zip(names, values):
                if value == "the preset's":
                    continue
                got = composed[experiment]
                for part in name.split("."):
                    got = got[part]
                assert str(got if got is not None else "null").replace("'", "") == value, (experiment, name, value, got)
                checked += 1
    assert checked >= 24
