"""`tampkit view`: the timeline it builds, and the page in a real headless browser (Chromium).

The browser test needs the OS's Chromium (`/usr/bin/chromium`, installed by .ci/run) and the
playwright package; without them it is skipped with the reason shown (`pytest -rs`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tampkit.world.replay import load_plan_document

CHROMIUM = os.environ.get("TAMPKIT_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
SHOTS = Path(os.environ.get("TAMPKIT_VIEWER_SHOTS", "/tmp/tampkit-viewer"))


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "plan.json"
    r = subprocess.run([sys.executable, "-m", "tampkit", "solve", "unpack", "resolution=0.1", "--json", str(out),
                        "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def test_timeline_follows_the_plan(plan_file):
    from tampkit.world.viewer import build_timeline

    doc = load_plan_document(plan_file, require_plan=True)
    tl = build_timeline(doc)
    assert len(tl) > len(doc["plan"]) and tl.step[0] == -1 and tl.step[-1] == len(doc["plan"]) - 1
    assert sorted(tl.bodies) == ["blue", "green", "red"]
    # the robot moves, and a picked box travels with the hand while it is carried
    assert np.abs(tl.robot[0] - tl.robot[-1]).max() > 0.05
    place = next(i for i, s in enumerate(doc["plan"]) if s["kind"] == "place")
    body = doc["plan"][place]["body"]
    start, end = tl.first_frame[place], (tl.first_frame[place + 1] if place + 1 < len(tl.first_frame) else len(tl))
    moved = np.linalg.norm(tl.bodies[body][end - 1, :3] - tl.bodies[body][start, :3])
    assert moved > 0.05
    # at the end the box stands where the plan put it (inside its goal region's rectangle)
    region = next(g for g in doc["scene"]["regions"] if doc["plan"][place]["args"][1].startswith(g["name"] + "_"))
    x, y = tl.bodies[body][-1, :2]
    assert abs(x - region["center"][0]) <= region["half_extents"][0] + 1e-6
    assert abs(y - region["center"][1]) <= region["half_extents"][1] + 1e-6


def test_view_refuses_bad_input(tampkit_cli, tmp_path, plan_file):
    doc = json.loads(plan_file.read_text())
    unsolved = tmp_path / "unsolved.json"
    unsolved.write_text(json.dumps({**doc, "solved": False, "plan": [], "reason": "time limit"}))
    r = tampkit_cli("view", str(unsolved))
    assert r.returncode == 2 and "holds no plan" in r.stderr and "Traceback" not in r.stderr
    r = tampkit_cli("view", str(plan_file), "--port", "http")
    assert r.returncode == 2 and "--port" in r.stderr
    r = tampkit_cli("view", "--help")
    assert r.returncode == 0 and "--port" in r.stdout and "ssh -L" in r.stdout


def _nonblank(png: bytes) -> tuple[float, int]:
    from io import BytesIO

    from PIL import Image

    img = np.asarray(Image.open(BytesIO(png)).convert("RGB"), dtype=np.int16)
    colours = len(np.unique(img.reshape(-1, 3) // 8, axis=0))
    return float(img.std()), colours


def test_page_renders_and_the_slider_moves_the_robot(plan_file, tmp_path):
    if not Path(CHROMIUM).exists():
        pytest.skip(f"no Chromium at {CHROMIUM} (.ci/run installs Debian's chromium; "
                    "or set TAMPKIT_CHROMIUM to a Chromium binary)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("the playwright package is not installed (pip install -e '.[test]')")
    proc = subprocess.Popen([sys.executable, "-m", "tampkit", "view", str(plan_file), "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        seen, m = "", None
        while m is None:                               # viser's own banner comes first
            line = proc.stdout.readline()
            assert line, seen                          # the viewer exited
            seen += line
            m = re.search(r"viewer: http://localhost:(\d+)", line)
        url = f"http://127.0.0.1:{m.group(1)}"
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(
                str(tmp_path / "profile"), executable_path=CHROMIUM, headless=True,
                viewport={"width": 1100, "height": 700},
                args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                      "--disable-background-networking", "--disable-component-update", "--disable-sync",
                      "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
            try:
                page = ctx.new_page()
                page.goto(url, wait_until="load", timeout=60_000)
                page.wait_for_selector("canvas", timeout=60_000)
                page.get_by_text(re.compile(r"frame 0 of \d+")).wait_for(timeout=60_000)
                time.sleep(2.0)                                # let the scene's meshes arrive and draw
                canvas = page.locator("canvas").first
                before = canvas.screenshot()
                SHOTS.mkdir(parents=True, exist_ok=True)
                (SHOTS / "viewer-frame0.png").write_bytes(before)
                std, colours = _nonblank(before)
                assert std > 10 and colours > 20, (std, colours)   # not a blank page
                total = int(re.search(r"frame 0 of (\d+)", page.content()).group(1))
                slider = page.locator("[role=slider]").first
                slider.focus()
                slider.press("End")                            # the slider to the plan's last frame
                page.get_by_text(f"frame {total} of {total}").wait_for(timeout=30_000)
                time.sleep(1.5)
                after = canvas.screenshot()
                (SHOTS / "viewer-last-frame.png").write_bytes(after)
                page.screenshot(path=str(SHOTS / "viewer-page.png"))
                assert "▶" in page.content()                   # the current step is marked in the list
                from io import BytesIO

                from PIL import Image

                a = np.asarray(Image.open(BytesIO(before)).convert("L"), dtype=np.int16)
                b = np.asarray(Image.open(BytesIO(after)).convert("L"), dtype=np.int16)
                changed = float((np.abs(a - b) > 24).mean())
                assert changed > 0.002, changed                # the robot (and the boxes) moved on screen
            finally:
                ctx.close()
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
