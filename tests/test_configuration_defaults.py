"""docs/configuration.md's defaults are what a run gets: each one against a real composition of conf/config.yaml."""

from __future__ import annotations

import re

from omegaconf import DictConfig, OmegaConf

from conftest import ROOT
from tampkit import config
from tampkit.plugins.manager import registry
from tampkit.reference import _show
from tampkit.tamp.settings import location_choice, plain

ROW = re.compile(r"^\| `([^`]+)` \| (.*?) \| `(.*)` \| .*\|$")
SETS = re.compile(r"^\| `([^`]+)` \| `([^`]+)` \| `(.*)` \|$")     # experiment | key | value


def _sections() -> dict[str, list[tuple[str, str, str]]]:
    """(key, type, default) rows under each heading of the page."""
    out: dict[str, list[tuple[str, str, str]]] = {}
    heading = ""
    for line in (ROOT / "docs" / "configuration.md").read_text().splitlines():
        if line.startswith("#"):
            heading = line.lstrip("# ").strip()
            continue
        m = ROW.match(line) or SETS.match(line)
        if m:
            out.setdefault(heading, []).append((m.group(1), m.group(2), m.group(3).replace("\\|", "|")))
    return out


def test_every_documented_default_is_what_a_composition_gives():
    reg = registry()
    sections = _sections()
    base = config.compose([], reg)
    checked = []
    for key, kind, doc in sections["Top-level settings"]:
        node = OmegaConf.select(base, key)
        if kind.startswith("Dict") or isinstance(node, DictConfig):
            continue              # filled by the plugins: their keys are checked below
        assert _show(plain(node)) == doc, (key, doc, plain(node))
        checked.append(key)
    assert "max_horizon" in checked and "seed" in checked
    # the experiment-only sections: each documented default is what an experiment that pulls the
    # section in and does not set the key composes, and each experiment's own value what it composes
    sets = {}
    for experiment, key, doc in sections["What each experiment sets"]:
        cfg = config.compose([f"+experiment={experiment.strip('`')}"], reg)
        assert _show(plain(OmegaConf.select(cfg, key))) == doc, (experiment, key, doc)
        sets.setdefault(key, set()).add(experiment.strip("`"))
        checked.append(f"{experiment}:{key}")
    for section in config.EXPERIMENT_SECTIONS:
        users = config.experiments_with(section)
        heading = next(h for h in sections if h.startswith(f"`{section}.*` ("))
        composed = {e: config.compose([f"+experiment={e}"], reg) for e in users}
        for key, kind, doc in sections[heading]:
            plain_users = [e for e in users if e not in sets.get(key, set())]
            assert plain_users, key
            for e in plain_users:
                assert _show(plain(OmegaConf.select(composed[e], key))) == doc, (e, key, doc)
            checked.append(key)
    assert "dataset.size" in checked and "train.lr" in checked and "train_nfc:train.epochs" in checked
    for name in sorted(reg.strategies):
        cfg = config.compose([f"strategy={name}"], reg)
        rows = sections[f"`strategy={name}` ({reg.strategies[name].distribution})"]
        assert rows
        for key, _, doc in rows:
            assert _show(plain(OmegaConf.select(cfg, key))) == doc, (name, key, doc)
            checked.append(key)
    for name in sorted(reg.checkers):
        heading = next(h for h in sections if h.startswith(f"`{name}` ("))
        for key, _, doc in sections[heading]:
            assert _show(plain(OmegaConf.select(base, key))) == doc, (key, doc)
            checked.append(key)
    for name in sorted(reg.locations):
        # null in the composed config means "not set on the command line": the generator's own
        # defaults apply, as for a scene that names the generator and sets nothing
        _, settings = location_choice(base, {"generator": name}, reg)
        heading = next((h for h in sections if h.startswith(f"`{name}` (")), None)   # none: no settings
        for key, _, doc in sections.get(heading, []):
            assert _show(getattr(settings, key.rsplit(".", 1)[1])) == doc, (key, doc)
            checked.append(key)
    assert len(checked) > 80 and any(k.startswith("locations.sampled.") for k in checked)


def test_the_run_gets_the_documented_max_horizon():
    """The bug this page had: the schema said 30, conf/config.yaml (and so every run) 100. Now the
    default has one home, the strategy's settings dataclass; the top-level key is a shortcut."""
    from tampkit.strategies.settings import IdtmpSettings

    cfg = config.compose([], registry())
    assert cfg.strategy.max_horizon == IdtmpSettings().max_horizon == 100 and cfg.max_horizon is None
    text = (ROOT / "docs" / "configuration.md").read_text()
    assert "| `strategy.max_horizon` | int | `100` |" in text and "| `max_horizon` | int or null | `null` |" in text
    assert config.compose(["max_horizon=7"], registry()).strategy.max_horizon == 7
