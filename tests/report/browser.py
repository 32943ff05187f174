"""A real headless browser for the viewer's tests: Debian's ``chromium`` driven by Playwright.

Playwright's own ``playwright install`` downloads are not used (the machine reaches no browser
CDN): the browser is ``/usr/bin/chromium`` (``apt-get install -y chromium``; ``.ci/run`` installs
it when missing). A missing browser fails the test with the command to install it, never skips.
"""

from __future__ import annotations

import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium() -> str:
    """The browser executable, or the test fails naming the apt command."""
    path = CHROMIUM if os.access(CHROMIUM, os.X_OK) else shutil.which("chromium")
    if not path:
        pytest.fail(
            f"{CHROMIUM} is missing: the viewer is tested in Debian's Chromium; install it with "
            "`apt-get update && apt-get install -y chromium` (.ci/run does this under CI)"
        )
    return path


def _variance(png: bytes) -> float:
    from PIL import Image

    with Image.open(io.BytesIO(png)) as im:
        return float(np.asarray(im.convert("L"), dtype=float).var())


def _diff(a: bytes, b: bytes) -> float:
    """Fraction of pixels that differ between two screenshots of the same size."""
    from PIL import Image

    with Image.open(io.BytesIO(a)) as x, Image.open(io.BytesIO(b)) as y:
        A = np.asarray(x.convert("RGB"), dtype=int)
        B = np.asarray(y.convert("RGB"), dtype=int)
    return float(np.mean(np.any(A != B, axis=-1)))


def check_view(
    page_path: Path,
    summary: dict,
    user_data_dir: Path,
    screenshot: Path | None = None,
    *,
    meshes: bool = False,
):
    """Open ``page_path`` from file:// with every non-file request aborted and check what a user
    sees; returns a dict of the measured values (for messages). ``meshes``: the page has URDF
    visual meshes, shown first, and its toggle to the ellipsoids changes the rendered frame."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is not installed: pip install -e '.[test]' (make test does)")
    exe = chromium()
    url = Path(page_path).resolve().as_uri()
    requests, errors, aborted = [], [], []
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(user_data_dir),
            executable_path=exe,
            args=FLAGS,
            headless=True,
            viewport={"width": 1500, "height": 1250},
            offline=True,
        )
        try:

            def route(r):
                if r.request.url.startswith("file://"):
                    r.continue_()
                else:
                    aborted.append(r.request.url)
                    r.abort()

            ctx.route("**/*", route)
            page = ctx.new_page()
            page.on("request", lambda r: requests.append(r.url))
            page.on(
                "console", lambda m: errors.append(m.text) if m.type in ("error", "warning") else 0
            )
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url, wait_until="load", timeout=30_000)
            page.wait_for_function("window.ltlabsView !== undefined", timeout=10_000)
            ready_ms = page.evaluate("window.ltlabsView.readyMs")
            scene = page.locator("#scene")
            first = scene.screenshot()
            row0 = page.eval_on_selector("#plan tr.current", "el => el.dataset.row")
            verdict = page.locator("#verdict")
            shown = verdict.get_attribute("data-status")
            text = verdict.inner_text()
            # the user's way: focus the scrubber and press End (the range input's own key)
            page.locator("#scrubber").focus()
            page.keyboard.press("End")
            last = scene.screenshot()
            k = page.evaluate("window.ltlabsView.sample()")
            n = page.evaluate("window.ltlabsView.samples")
            row1 = page.eval_on_selector("#plan tr.current", "el => el.dataset.row")
            toggle = page.locator("#meshes")
            has_toggle = toggle.is_visible()
            mesh_first = page.evaluate("window.ltlabsView.meshes()")
            mesh_changed = None
            if has_toggle:
                # close up (the robots at this sample fill the view), then meshes → ellipsoids
                page.locator('#views button[data-view="robots"]').click()
                close = scene.screenshot()
                toggle.click()
                ellipsoids = scene.screenshot()
                mesh_changed = _diff(close, ellipsoids)
                mesh_after = page.evaluate("window.ltlabsView.meshes()")
                toggle.click()
                assert mesh_after != mesh_first
            automata_cur = page.evaluate("document.querySelectorAll('.st.cur').length")
            automata = page.evaluate("document.querySelectorAll('svg.automaton').length")
            if screenshot is not None:
                page.locator("#scrubber").focus()
                page.keyboard.press("Home")
                for _ in range(max(1, n // 3)):
                    page.keyboard.press("ArrowRight")
                page.screenshot(path=str(screenshot), full_page=True)
        finally:
            ctx.close()
    measured = {
        "requests": requests,
        "aborted": aborted,
        "errors": errors,
        "variance_first": _variance(first),
        "changed": _diff(first, last),
        "rows": (row0, row1),
        "verdict": (shown, text),
        "sample": (k, n),
        "automata": (automata, automata_cur),
        "ready_ms": ready_ms,
        "mesh_toggle": (has_toggle, mesh_first, mesh_changed),
    }
    assert not aborted, f"the page tried the network: {aborted}"
    assert all(u.startswith("file://") for u in requests), requests
    assert requests == [url], requests  # the page alone: no other file either
    assert not errors, f"console errors: {errors}"
    assert measured["variance_first"] > 100.0, measured  # not a blank canvas
    assert k == n - 1
    assert measured["changed"] > 0.002, measured  # the scene moved with the cursor
    assert has_toggle == mesh_first == meshes, measured["mesh_toggle"]
    if meshes:  # meshes and ellipsoids are different pictures of the same frame
        assert mesh_changed is not None and mesh_changed > 0.002, measured["mesh_toggle"]
    ver = summary["verification"]["status"]
    assert shown == ver and ver in text, (shown, text, ver)
    # the plan row of the first and of the last executed round (plan numbers, below the suffix
    # repeats) is the one highlighted at the first and the last sample
    first_i, last_i = summary["rounds"][0]["index"], summary["rounds"][-1]["index"]
    if last_i < len(summary["plan"]["rounds"]):
        assert (row0, row1) == (str(first_i), str(last_i)), measured["rows"]
    return measured


def summary_of(run_dir: Path) -> dict:
    return json.loads((Path(run_dir) / "summary.json").read_text(encoding="utf-8"))
