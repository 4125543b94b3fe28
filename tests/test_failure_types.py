"""The typed failure contract (tampkit.core.failure): strings become enums, a wrong value is an error where it is made."""

from __future__ import annotations

import warnings

import pytest

from tampkit.core.failure import Failure, FailureKind, Stage
from tampkit.core.feasibility import FeasibilityResult


def test_strings_become_enums_and_lists_tuples():
    f = Failure("departure", "loaded", [["c"], ["a", "b"]], ["table", "c"])
    assert f.stage is Stage.DEPARTURE and f.kind is FailureKind.LOADED
    assert f.blocking == (("c",), ("a", "b")) and f.collisions == ("table", "c")
    assert f.to_json() == {"stage": "departure", "kind": "loaded", "blocking": [["c"], ["a", "b"]],
                           "collisions": ["table", "c"]}
    assert Failure().blocking is None and Failure(blocking=[]).blocking == ()     # not said, against "nothing frees it"
    assert hash(f) == hash(Failure(Stage.DEPARTURE, FailureKind.LOADED, (("c",), ("a", "b")), ("table", "c")))


def test_a_misspelt_stage_is_an_error_naming_the_field_and_the_fix():
    with pytest.raises(ValueError, match=r"Failure.stage: 'Departure' is not a Stage \(did you mean 'departure'\?\); "
                                         r"expected one of grasp, departure, transfer, arrival, occupied, start"):
        Failure(stage="Departure")
    with pytest.raises(ValueError, match=r"Failure.kind: 'colision' is not a FailureKind \(did you mean 'collision'"):
        Failure(kind="colision")
    with pytest.raises(TypeError, match=r"Failure.stage: expected a Stage"):
        Failure(stage=3)


@pytest.mark.parametrize("blocking, collisions", [("ab", ()), ([["a"], "b"], ()), ([[1]], ()), (None, "table"),
                                                  (None, [None])])
def test_body_lists_must_be_lists_of_names(blocking, collisions):
    with pytest.raises(TypeError, match=r"Failure\.(blocking|collisions)"):
        Failure(Stage.GRASP, blocking=blocking, collisions=collisions)


def test_a_result_carries_a_failure_only_when_infeasible():
    r = FeasibilityResult(False, "mine", failure=Failure(Stage.OCCUPIED, collisions=["blue"]))
    assert r.failure.stage is Stage.OCCUPIED and r.details == {}
    with pytest.raises(ValueError, match="a feasible answer has no failure"):
        FeasibilityResult(True, "mine", failure=Failure(Stage.GRASP))
    with pytest.raises(TypeError, match=r"FeasibilityResult.failure \(checker 'mine'\): expected"):
        FeasibilityResult(False, "mine", failure={"stage": "grasp"})


def test_a_refiner_of_the_old_contract_still_teaches_and_is_checked():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = FeasibilityResult(False, "old", details={"stage": "occupied", "failure": "occupied",
                                                     "collisions": ["blue"], "path_time": 0.1})
    assert r.failure == Failure(Stage.OCCUPIED, FailureKind.OCCUPIED, None, ("blue",))
    assert any(issubclass(w.category, DeprecationWarning) and "'old'" in str(w.message) for w in caught)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match="'Departure' is not a Stage"):
            FeasibilityResult(False, "old", details={"stage": "Departure"})
    assert FeasibilityResult(False, "screen", details={"abstained": "x"}).failure is None   # other extras: no failure
