"""The shipped packs beyond Unpack: regrasp (a side grasp is forced) and pack (six boxes, 12 actions)."""

from __future__ import annotations

import json

import pytest

from tampkit.world.replay import check_plan_document, load_plan_document


@pytest.mark.parametrize("pack,resolution,length", [("regrasp", 0.05, 4), ("pack", 0.1, 12)])
def test_pack_solves_with_a_checked_plan(tampkit_cli, tmp_path, pack, resolution, length):
    out = tmp_path / "plan.json"
    r = tampkit_cli("solve", pack, f"resolution={resolution}", "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    doc = load_plan_document(out, require_plan=True)           # the JSON Schema holds
    assert doc["solved"] and len(doc["plan"]) == length
    assert check_plan_document(doc) == []                       # an independent dense replay
    steps = doc["plan"]
    if pack == "regrasp":
        # the board over the parcel leaves no room for a grasp from above, the slot's walls none for a
        # hand beside it: picked from a side, put down, picked again from above, put into the slot
        assert [s["kind"] for s in steps] == ["pick", "place", "pick", "place"]
        assert steps[0]["direction"] != "+z" and steps[1]["args"][1].startswith("bench_")
        assert steps[2]["direction"] == "+z" and steps[3]["args"][1].startswith("shelf_")
    else:
        placed = {s["body"]: s["args"][1] for s in steps if s["kind"] == "place"}
        assert sorted(placed) == [f"b{i}" for i in range(1, 7)]
        assert all(loc.startswith("tray_") for loc in placed.values())
        assert len(set(placed.values())) == 6                    # one box per location


def test_regrasp_top_grasp_is_blocked(tampkit_cli):
    r = tampkit_cli("check", "regrasp", "(pick-up parcel start_0_0 pz)", "resolution=0.05", "--json")
    assert r.returncode == 1, r.stderr
    answer = json.loads(r.stdout)
    assert answer["feasible"] is False and answer["direction"] == "+z"
    r = tampkit_cli("check", "regrasp", "(pick-up parcel start_0_0 nx)", "resolution=0.05")
    assert r.returncode == 0 and "feasible" in r.stdout, r.stderr
