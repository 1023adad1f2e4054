"""The HTML view in a real browser: headless Chromium driven by Playwright.

Opens a page written by :func:`apfnav.plots.html.write_html` from ``file://`` with every
network request refused, and checks that nothing is logged as an error, that the 3D
canvas is drawn (pixel statistics of a screenshot), and that moving the time slider
changes the picture. Skipped when Playwright's Python package or a Chromium executable is
missing (``.ci/run`` installs Debian's ``chromium``; ``APFNAV_CHROMIUM`` names another
executable). The screenshots are kept in ``APFNAV_SCREENSHOTS`` when it is set.
"""

from __future__ import annotations

import io
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("plotly", reason="the HTML view needs plotly (the view extra)")
sync_api = pytest.importorskip(
    "playwright.sync_api", reason="the browser test needs playwright (pip install playwright)")

from apfnav.plots.html import DIV_ID, write_html  # noqa: E402
from apfnav.plots.html_run import Budget  # noqa: E402
from apfnav.scenarios import parse_scenario  # noqa: E402
from apfnav.sim.simulate import simulate  # noqa: E402

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]

SCENARIO = """\
name = "browser-3d"
dimension = 3
dt = 0.1
duration = 40.0
[start]
position = [0.0, 0.0, -20.0]
[goal]
position = [40.0, 0.0, -20.0]
radius = 2.0
[vehicle]
model = "point"
speed = 1.5
[sensor]
model = "omni"
range = 10.0
rays = 24
[[obstacles]]
type = "sphere"
center = [20.0, 1.0, -20.0]
radius = 3.0
[[obstacles]]
type = "box"
min = [28.0, -9.0, -30.0]
max = [31.0, -5.0, -12.0]
[[obstacles]]
type = "heightfield"
origin = [-10.0, -20.0]
spacing = 20.0
heights = [[-45.0, -44.0], [-44.0, -42.0], [-43.0, -41.0], [-45.0, -43.0]]
"""


def _chromium() -> str | None:
    env = os.environ.get("APFNAV_CHROMIUM")
    if env:
        return env
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


@pytest.fixture(scope="module")
def browser_page(tmp_path_factory):
    exe = _chromium()
    if exe is None:
        pytest.skip("no Chromium found (apt-get install chromium, or set APFNAV_CHROMIUM)")
    d = tmp_path_factory.mktemp("browser")
    sc = parse_scenario(SCENARIO, "browser-3d")
    runs = [simulate(sc, c, record=True) for c in ("potential", "plain")]
    html = write_html(runs, d / "view.html", budget=Budget(frames=40))
    started = time.perf_counter()
    with sync_api.sync_playwright() as pw:
        try:
            ctx = pw.chromium.launch_persistent_context(
                str(d / "profile"), executable_path=exe, headless=True, args=FLAGS,
                viewport={"width": 1300, "height": 800})
        except sync_api.Error as exc:
            pytest.skip(f"Chromium at {exe} does not start: {str(exc).splitlines()[0]}")
        log: list[tuple[str, str]] = []
        requests: list[str] = []

        def refuse(route):
            requests.append(route.request.url)
            route.abort()

        ctx.route("http*://**/*", refuse)  # the page must need no network
        page = ctx.pages[0] if ctx.pages else ctx.new_page()
        page.on("console", lambda m: log.append((m.type, m.text)))
        page.on("pageerror", lambda e: log.append(("pageerror", str(e))))
        page.goto(html.as_uri())
        page.wait_for_function(
            f"() => {{ const d = document.getElementById('{DIV_ID}');"
            f" return d && d._fullLayout && d.querySelector('.gl-container canvas'); }}",
            timeout=20_000)
        page.wait_for_timeout(1000)
        print(f"page written and opened in {time.perf_counter() - started:.1f} s")
        yield page, log, requests, d
        ctx.close()


def _pixels(png: bytes) -> np.ndarray:
    from matplotlib.image import imread

    return imread(io.BytesIO(png), format="png")[..., :3]


def _scene(page):
    box = page.locator(f"#{DIV_ID} .gl-container canvas").first.bounding_box()
    assert box and box["width"] > 200 and box["height"] > 200, box
    return box


def _keep(png: bytes, name: str) -> None:
    where = os.environ.get("APFNAV_SCREENSHOTS")
    if where:
        Path(where).mkdir(parents=True, exist_ok=True)
        (Path(where) / name).write_bytes(png)


def test_page_opens_offline_without_errors_and_draws_the_scene(browser_page):
    page, log, requests, _ = browser_page
    errors = [(kind, text) for kind, text in log if kind in ("error", "pageerror")]
    assert not errors, errors
    assert not requests, f"the page asked the network for {requests}"
    shot = page.screenshot(clip=_scene(page))
    _keep(shot, "scene-start.png")
    px = _pixels(shot)
    not_white = np.mean(np.any(px < 0.92, axis=-1))
    assert not_white > 0.05, f"the 3D canvas looks blank ({not_white:.1%} drawn)"
    assert float(px.std()) > 0.05
    colours = np.unique((px * 31).astype(np.int16).reshape(-1, 3), axis=0).shape[0]
    assert colours > 40  # shaded surfaces, not a flat fill
    # the metrics panel is beside the plot, not under it
    aside = page.locator("aside").bounding_box()
    plot = page.locator(f"#{DIV_ID}").bounding_box()
    assert aside["x"] >= plot["x"] + plot["width"] - 1
    assert "min clearance" in page.locator("aside").inner_text()


def test_moving_the_slider_changes_the_picture(browser_page):
    page, log, _, _ = browser_page
    before = _pixels(page.screenshot(clip=_scene(page)))
    rail = page.locator(f"#{DIV_ID} .slider-rail-rect").bounding_box()
    assert rail, "no time slider"
    page.mouse.click(rail["x"] + 0.6 * rail["width"], rail["y"] + rail["height"] / 2)
    page.wait_for_function(f"() => document.getElementById('{DIV_ID}')"
                           f"._fullLayout.sliders[0].active > 0", timeout=5000)
    page.wait_for_timeout(800)
    active = page.evaluate(f"() => document.getElementById('{DIV_ID}')"
                           f"._fullLayout.sliders[0].active")
    assert 15 <= active <= 30  # 60 % of the 40 frames
    shot = page.screenshot(clip=_scene(page))
    _keep(shot, "scene-slider.png")
    after = _pixels(shot)
    changed = np.mean(np.any(np.abs(after - before) > 0.1, axis=-1))
    assert changed > 0.001, f"the picture did not change ({changed:.3%} of the pixels)"
    shown = page.evaluate(f"() => Array.from(document.querySelectorAll("
                          f"'#{DIV_ID} .slider-container text'), e => e.textContent)"
                          f".filter(s => s.startsWith('t = '))")
    assert len(shown) == 1 and shown[0] != "t = 0.0 s", shown  # the time it shows
    errors = [(kind, t) for kind, t in log if kind in ("error", "pageerror")]
    assert not errors, errors
