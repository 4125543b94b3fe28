"""train.init: training starts from a checkpoint's weights (fine-tuning); a file that does not fit is an input error."""

from __future__ import annotations

from pathlib import Path

import pytest

from tampkit.errors import InputError

SHIPPED = Path(__file__).resolve().parents[1] / "tampkit" / "feasibility" / "checkpoints" / "nfc.safetensors"


def test_initial_weights_are_the_checkpoints_and_must_fit():
    import torch
    from safetensors.torch import load_file

    from tampkit.feasibility.models import FeasibilityNet, architecture
    from tampkit.feasibility.training import check_settings, initial_weights

    model = FeasibilityNet(architecture({"name": "nfc", "hidden": [128, 128, 128, 128]}))
    initial_weights(SHIPPED, model)
    want = load_file(str(SHIPPED))
    assert all(torch.equal(model.state_dict()[k], want[k]) for k in want)
    narrow = FeasibilityNet(architecture({"name": "nfc"}))      # the paper's 50-wide layers: other shapes
    with pytest.raises(InputError) as err:
        initial_weights(SHIPPED, narrow)
    assert err.value.source == "train.init" and "do not fit" in str(err.value)
    with pytest.raises(InputError) as err:
        check_settings({"init": "/nonexistent/nfc.safetensors"})
    assert err.value.source == "train.init"
