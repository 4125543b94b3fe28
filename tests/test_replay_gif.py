"""The rendered GIF shows where bodies may be put: the regions are drawn (issue 19)."""

from __future__ import annotations

import numpy as np
from PIL import Image

from conftest import DOMAINS
from tampkit.world.replay import REGION_COLOR, check_plan_document, render_gif, scene_document
from tampkit.world.scene import load_scene


def _tinted_pixels(path) -> int:
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=float) / 255.0
    return int((np.abs(rgb - np.asarray(REGION_COLOR[:3])).max(axis=2) < 0.08).sum())


def test_the_gif_draws_the_regions(tmp_path):
    doc = {"scene": scene_document(load_scene(DOMAINS / "unpack" / "scene.yaml")), "plan": []}
    with_regions = render_gif(doc, tmp_path / "with.gif", size=(160, 120))
    doc_without = {"scene": {**doc["scene"], "regions": []}, "plan": []}
    without = render_gif(doc_without, tmp_path / "without.gif", size=(160, 120))
    assert _tinted_pixels(with_regions) > 200 and _tinted_pixels(without) == 0
    # drawn only: the plates are no bodies of the replay
    assert check_plan_document(doc) == []
