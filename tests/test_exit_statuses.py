"""A bug is told apart from "no plan" (1), bad input (2) and an interrupt (130): exit status 70 with its traceback."""

from __future__ import annotations

import pytest

from tampkit import cli
from tampkit.errors import InputError


def _injected(*args, **kwargs):
    raise KeyError("an injected bug")


def test_an_injected_bug_is_an_internal_error(monkeypatch, capsys):
    monkeypatch.setattr("tampkit.from_config.solve", _injected)
    code = cli.main(["solve", "blocksworld", "p01"])
    err = capsys.readouterr().err
    assert code == cli.EXIT_INTERNAL_ERROR == 70
    assert "Traceback" in err and "_injected" in err
    assert err.strip().splitlines()[-1] == ("tampkit: internal error (a bug, please report): "
                                            "KeyError: 'an injected bug'")


def test_bad_input_stays_exit_2_without_a_traceback(monkeypatch, capsys):
    def bad(*args, **kwargs):
        raise InputError("is wrong", source="somewhere.yaml", line=3)

    monkeypatch.setattr("tampkit.from_config.solve", bad)
    assert cli.main(["solve", "blocksworld", "p01"]) == 2
    err = capsys.readouterr().err
    assert err == "tampkit: error: somewhere.yaml:3: is wrong\n"


@pytest.mark.parametrize("where", ["usage", "docs"])
def test_the_status_is_documented(where):
    from conftest import ROOT

    text = cli.usage() if where == "usage" else (ROOT / "docs" / "cli.md").read_text()
    assert "70 internal error" in text
