"""Plugins: built-ins register through the hooks; a third-party entry point is found and usable."""

from __future__ import annotations

import json
import shutil

import pytest

from conftest import ROOT
from tampkit.plugins.manager import registry

EXAMPLE = ROOT / "examples" / "reach_screen"


def test_builtins_register_through_the_hooks():
    reg = registry()
    assert "idtmp" in reg.strategies and "motion" in reg.checkers
    assert {"unpack", "blocksworld", "hanoi"} <= set(reg.domains)
    assert "sweep" in reg.experiments
    assert reg.checkers["motion"].distribution == "tampkit"
    assert reg.checkers["motion"].spec.refines is True


def test_plugins_command_lists_distributions(tampkit_cli):
    r = tampkit_cli("plugins")
    assert r.returncode == 0
    for name in ("idtmp", "motion", "unpack", "sweep"):
        assert name in r.stdout
    assert "tampkit" in r.stdout


@pytest.fixture
def installed_example(tmp_path):
    """The example plugin as pip would install it: its module and a dist-info with entry points."""
    site = tmp_path / "site"
    shutil.copytree(EXAMPLE / "tampkit_reach", site / "tampkit_reach")
    info = site / "tampkit_reach-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tampkit-reach\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[tampkit]\nreach = tampkit_reach\n")
    return {"PYTHONPATH": str(site)}


def test_third_party_checker_is_listed_and_usable(tampkit_cli, tmp_path, installed_example):
    r = tampkit_cli("plugins", env=installed_example)
    assert r.returncode == 0, r.stderr
    line = next(l for l in r.stdout.splitlines() if l.strip().startswith("reach"))
    assert "tampkit-reach" in line and "screen" in line
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "feasibility=reach", "--json", str(out),
                    env=installed_example)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["problem"]["pipeline"] == ["reach", "motion"]
    assert doc["stats"]["classifier_calls"] > 0
    # its settings are validated like a built-in's
    r = tampkit_cli("solve", "unpack", "feasibility=reach", "checkers.reach.max_reach=far", env=installed_example)
    assert r.returncode == 2 and "checkers.reach.max_reach" in r.stderr
    # a screen that wrongly rejects everything only prunes: when the last horizon is exhausted what
    # it rejected is re-admitted, and the motion planner finds the plan anyway
    r = tampkit_cli("solve", "unpack", "resolution=0.1", "feasibility=reach", "checkers.reach.max_reach=0.1",
                    "max_horizon=6", "--json", str(out), env=installed_example)
    assert r.returncode == 0, r.stdout
    doc = json.loads(out.read_text())
    assert len(doc["plan"]) == 6 and doc["stats"]["readmitted"] > 0
    assert doc["stats"]["cleared_constraints"] == 0        # the motion planner's constraints were kept
    assert any("re-admitted" in n for n in doc["notes"])


# -- what the manager checks ------------------------------------------------------------------------

import types
from dataclasses import dataclass as _dataclass

from tampkit.errors import InputError
from tampkit.plugins import manager


@_dataclass
class _Dist:
    name: str


class _EntryPoint:
    """An installed entry point as importlib.metadata gives it: name, value, distribution, load()."""

    def __init__(self, name: str, module: types.ModuleType | Exception, dist: str = "tampkit-test-plugin"):
        self.name, self.value, self.dist, self._module = name, f"{name}_module", _Dist(dist), module

    def load(self):
        if isinstance(self._module, Exception):
            raise self._module
        return self._module


def _plugin(**functions) -> types.ModuleType:
    m = types.ModuleType("a_test_plugin")
    for name, f in functions.items():
        setattr(m, name, f)
    return m


def _registry(*eps) -> manager.Registry:
    return manager.collect(manager.plugin_manager(list(eps)))


def test_a_misspelt_hook_is_refused_naming_the_plugin_and_its_distribution():
    from tampkit.plugins import hookimpl

    for misspelt in (hookimpl(lambda: []), lambda: []):       # marked, and not marked (as pytest takes pytest_*)
        with pytest.raises(InputError) as err:
            _registry(_EntryPoint("speller", _plugin(tampkit_register_checker=misspelt)))
        text = str(err.value)
        assert "'speller' (tampkit-test-plugin)" in text and "tampkit_register_checker" in text
        assert "did you mean tampkit_register_checkers" in text


def test_a_spec_of_the_wrong_kind_is_refused_naming_the_plugin():
    from tampkit.plugins import StrategySpec, hookimpl

    spec = StrategySpec("mine", "somewhere:Strategy")
    with pytest.raises(InputError) as err:
        _registry(_EntryPoint("mixup", _plugin(tampkit_register_checkers=hookimpl(lambda: [spec]))))
    text = str(err.value)
    assert "'mixup' (tampkit-test-plugin)" in text and "returned a StrategySpec" in text
    assert "expected CheckerSpec" in text and "tampkit_register_strategies" in text
    with pytest.raises(InputError, match="returned dict, expected a list of CheckerSpec"):
        _registry(_EntryPoint("mixup", _plugin(tampkit_register_checkers=hookimpl(lambda: {"a": spec}))))


def test_a_plugin_that_fails_to_import_or_whose_hook_raises_is_left_out_and_named():
    from tampkit.plugins import hookimpl

    def boom():
        raise RuntimeError("no licence file")

    reg = _registry(_EntryPoint("gone", ModuleNotFoundError("No module named 'numpyy'")),
                    _EntryPoint("raiser", _plugin(tampkit_register_checkers=hookimpl(boom)), dist="raiser-dist"))
    assert set(reg.broken) == {"gone", "raiser"}
    assert "numpyy" in reg.broken["gone"].error and "RuntimeError: no licence file" in reg.broken["raiser"].error
    assert "idtmp" in reg.strategies and "motion" in reg.checkers      # the rest still registered
    with pytest.raises(InputError) as err:
        reg.get("checkers", "reach")
    assert "plugin 'gone' (tampkit-test-plugin) is broken" in str(err.value)


def test_implementations_named_as_module_attr_are_imported_on_first_use():
    import sys

    from tampkit.plugins import CheckerSpec, Lazy, hookimpl

    sys.modules.pop("tampkit_yes_checker", None)
    spec = CheckerSpec("lazy-yes", "tampkit_yes_checker:YesToEverything", refines=False)
    wrong = CheckerSpec("lazy-wrong", "tampkit_yes_checker:NoSuchChecker", refines=False)
    reg = _registry(_EntryPoint("lazy", _plugin(tampkit_register_checkers=hookimpl(lambda: [spec, wrong]))))
    got = reg.get("checkers", "lazy-yes")
    assert isinstance(got.factory, Lazy) and "tampkit_yes_checker" not in sys.modules
    sys.path.insert(0, str(ROOT / "tests" / "data" / "yes_plugin"))
    try:
        assert got.factory.load().__name__ == "YesToEverything" and "tampkit_yes_checker" in sys.modules
        with pytest.raises(InputError, match=r"plugin 'lazy' \(tampkit-test-plugin\): tampkit_yes_checker has no "
                                             r"NoSuchChecker"):
            reg.get("checkers", "lazy-wrong").factory(None)
    finally:
        sys.path.remove(str(ROOT / "tests" / "data" / "yes_plugin"))
        sys.modules.pop("tampkit_yes_checker", None)


def test_listing_the_plugins_imports_no_implementation():
    import subprocess
    import sys

    code = ("import sys; from tampkit.plugins.manager import registry; r = registry(); "
            "print(sorted(m for m in ('tampkit.feasibility.motion', 'tampkit.feasibility.learned', "
            "'tampkit.strategies.idtmp', 'tampkit.experiments.sweep', 'numpy', 'ompl', 'pybullet') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_a_broken_installed_plugin_leaves_the_other_commands_working(tampkit_cli, tmp_path):
    site = tmp_path / "site"
    (site / "tampkit_broken").mkdir(parents=True)
    (site / "tampkit_broken" / "__init__.py").write_text("import numpyy  # a typo of the plugin's author\n")
    info = site / "tampkit_broken-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tampkit-broken\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[tampkit]\nbroken = tampkit_broken\n")
    env = {"PYTHONPATH": str(site), "TAMPKIT_TRACE_PLUGINS": "1"}
    r = tampkit_cli("plugins", env=env)
    assert r.returncode == 0, r.stderr
    assert "broken  (tampkit-broken) [broken]" in r.stdout and "numpyy" in r.stdout
    r = tampkit_cli("solve", "blocksworld", "p01", env=env)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("plugin 'broken' (tampkit-broken) is broken") == 1       # reported once
    assert "Traceback" not in r.stderr
    # the trace names each hook call and each implementation imported on first use
    assert "tampkit_register_checkers() of 'tampkit.builtins' (tampkit)" in r.stderr \
        or "tampkit_register_checkers() of 'builtins' (tampkit)" in r.stderr
    assert "imported tampkit.strategies.idtmp:Idtmp for strategy 'idtmp'" in r.stderr
    assert "tampkit.feasibility.motion" not in r.stderr                  # a symbolic solve needs no checker


def test_a_misspelt_hook_of_an_installed_plugin_is_exit_2_naming_it(tampkit_cli, tmp_path):
    site = tmp_path / "site"
    (site / "tampkit_typo").mkdir(parents=True)
    (site / "tampkit_typo" / "__init__.py").write_text(
        "from tampkit.plugins import hookimpl\n\n@hookimpl\ndef tampkit_register_checker():\n    return []\n")
    info = site / "tampkit_typo-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tampkit-typo\nVersion: 0.1.0\n")
    (info / "entry_points.txt").write_text("[tampkit]\ntypo = tampkit_typo\n")
    r = tampkit_cli("plugins", env={"PYTHONPATH": str(site)})
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "plugin 'typo' (tampkit-typo) implements tampkit_register_checker" in r.stderr
    assert "did you mean tampkit_register_checkers?" in r.stderr
