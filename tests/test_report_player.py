"""The run player in headless Chromium: it plays, scrubs, changes speed and answers the keyboard;
the robot it draws at frame k stands at row k of that run in ``steps.csv`` (pose and reference
point, compared with the CSV's own numbers; the pixel under the drawn centre has the run's colour);
a long run is decimated and says so."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest

from tests.browser import browser_page
from tests.conftest import ROOT
from tests.test_report import LINE
from workbench.report.build import build_report

SPEC = """
[report]
name = "player"
scenarios = ["paper.toml", "line.toml"]
figures = ["errors"]
tables = ["metrics"]
[[controllers]]
type = "kanayama"
[[controllers]]
type = "samson"
"""



@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("player")
    shutil.copy(ROOT / "scenarios" / "paper.toml", folder / "paper.toml")
    (folder / "line.toml").write_text(LINE.format(duration=40.0).replace("ts = 0.1", "ts = 0.01"),
                                      encoding="utf-8")   # 4001 samples: decimated
    (folder / "spec.toml").write_text(SPEC, encoding="utf-8")
    build_report(folder / "spec.toml", folder / "rep")
    return folder / "rep"


def _player(page, scenario):
    return f"document.querySelector('.wb-player[data-scenario=\"{scenario}\"]').wbPlayer"


def test_drawn_robot_at_frame_k_is_row_k_of_steps_csv(report):
    steps = pd.read_csv(report / "steps.csv")
    paper = steps[steps["scenario"] == "paper"]
    with browser_page() as page:
        page.goto((report / "report.html").as_uri())
        P = _player(page, "paper")
        frames = page.evaluate(f"{P}.data.frames")
        drawn = page.evaluate(f"(ks) => ks.map(k => {{ {P}.setFrame(k); return [{P}.frame, {P}.drawn]; }})", [0, 1, 37, 150, frames - 1])
        assert not page.errors, page.errors
    assert frames == len(paper[paper["controller"] == "kanayama"])               # 301 samples: no decimation
    for k, shown in drawn:
        for label in ("kanayama", "samson"):
            row = paper[paper["controller"] == label].iloc[k]
            d = shown[label]
            assert (d["x"], d["y"], d["theta"], d["x_ref"], d["y_ref"]) == \
                (row["x"], row["y"], row["theta"], row["x_ref"], row["y_ref"])   # the CSV's own numbers, exactly


def test_the_pixel_under_the_drawn_robot_has_its_colour(report):
    with browser_page() as page:
        page.goto((report / "report.html").as_uri())
        P = _player(page, "paper")
        # show only samson, at a frame where it is away from the reference point, and read the canvas
        page.locator('.wb-player[data-scenario="paper"] .wb-legend input[value="kanayama"]').uncheck()
        pixel = page.evaluate(f"""(() => {{ const p = {P}; p.setFrame(120); const d = p.drawn.samson;
            const c = document.querySelector('.wb-player[data-scenario="paper"] .wb-world');
            const r = window.devicePixelRatio || 1;
            const px = c.getContext('2d').getImageData(Math.round(d.px * r), Math.round(d.py * r), 1, 1).data;
            const far = c.getContext('2d').getImageData(Math.round((d.px + 40) * r), Math.round((d.py + 40) * r), 1, 1).data;
            return [Array.from(px), Array.from(far), Object.keys(p.drawn)]; }})()""")
        assert not page.errors, page.errors
    centre, far, shown = pixel
    assert shown == ["samson"]
    orange = np.array([0xFF, 0x7F, 0x0E])        # samson is the second controller: matplotlib's C1
    assert np.abs(np.array(centre[:3]) - orange).max() <= 0.15 * 255 + 1     # body alpha 0.85 over whatever lies below
    assert np.abs(np.array(far[:3]) - orange).max() > 60


def test_play_pause_scrub_speed_and_keyboard(report):
    with browser_page() as page:
        page.goto((report / "report.html").as_uri())
        P = _player(page, "paper")
        box = page.locator('.wb-player[data-scenario="paper"]')
        box.locator(".wb-speed").select_option("8")
        box.locator(".wb-play").click()
        page.wait_for_timeout(700)
        moving = page.evaluate(f"[{P}.playing, {P}.frame]")
        box.locator(".wb-play").click()
        stopped = page.evaluate(f"{P}.frame")
        page.wait_for_timeout(300)
        assert page.evaluate(f"{P}.frame") == stopped and not page.evaluate(f"{P}.playing")
        box.locator(".wb-scrub").fill("200")
        assert page.evaluate(f"{P}.frame") == 200
        assert "t = 20.00 s" in box.locator(".wb-time").inner_text()
        box.focus()
        page.keyboard.press("ArrowRight")
        assert page.evaluate(f"{P}.frame") == 201
        page.keyboard.press("Shift+ArrowLeft")
        assert page.evaluate(f"{P}.frame") == 191
        page.keyboard.press("End")
        assert page.evaluate(f"{P}.frame") == 300
        page.keyboard.press("Home")
        assert page.evaluate(f"{P}.frame") == 0
        page.keyboard.press("-")
        assert page.evaluate(f"{P}.speed") == 4
        page.keyboard.press(" ")
        page.wait_for_timeout(400)
        assert page.evaluate(f"{P}.playing") and page.evaluate(f"{P}.frame") > 0
        assert not page.errors, page.errors
    assert moving[0] and moving[1] > 5


def test_a_long_run_is_decimated_and_says_so(report):
    steps = pd.read_csv(report / "steps.csv")
    line = steps[(steps["scenario"] == "line") & (steps["controller"] == "kanayama")]
    with browser_page() as page:
        page.goto((report / "report.html").as_uri())
        P = _player(page, "line")
        data = page.evaluate(f"[{P}.data.frames, {P}.data.samples, {P}.data.index, {P}.data.note]")
        k = 1234
        page.evaluate(f"{P}.setFrame({k})")
        d = page.evaluate(f"{P}.drawn.kanayama")
        assert not page.errors, page.errors
    frames, samples, index, note = data
    assert samples == len(line) == 4001 and frames <= 3001 and index[-1] == 4000
    assert "one frame every 2 samples (2001 of 4001" in note
    row = line.iloc[index[k]]
    assert (d["x"], d["y"], d["theta"]) == (row["x"], row["y"], row["theta"])
    html_text = (report / "report.html").read_text(encoding="utf-8")
    assert "https://" not in html_text and "http://" not in html_text


def test_the_reference_label_covers_no_robot_and_the_legend_names_it(report):
    """At frames where the robots crowd the reference point (the approach, the cusps), the label
    "reference point" is drawn in a box that no robot body overlaps (each robot's half-diagonal,
    from its drawn centre and the drawing's own metres-to-pixels scale), and the legend keys it."""
    frames = [0, 20, 75, 95, 150, 225, 300]
    with browser_page() as page:
        page.goto((report / "report.html").as_uri())
        P = _player(page, "paper")
        got = page.evaluate(f"""(ks) => ks.map(k => {{ const p = {P}; p.setFrame(k);
            const a = p.toPixel(0, 0), b = p.toPixel(1, 0);
            return [p.refLabel, p.drawn, b[0] - a[0], p.data.robot.axle_length]; }})""", frames)
        legend = page.locator(".wb-player[data-scenario='paper'] .wb-legend").inner_text()
        assert not page.errors, page.errors
    assert "reference point" in legend and "cusp" in legend
    for box, drawn, scale, axle in got:
        assert box["w"] > 20 and box["h"] > 8 and not box["covered"]
        for robot in drawn.values():
            dx = max(box["x"] - robot["px"], 0.0, robot["px"] - box["x"] - box["w"])
            dy = max(box["y"] - robot["py"], 0.0, robot["py"] - box["y"] - box["h"])
            assert np.hypot(dx, dy) >= 0.7 * axle * scale, (box, robot)
