"""The report as a person sees it: headless Chromium renders index.html, its DOM holds the captions, the claims
in words and the thesis-vs-ricl numbers, and its screenshot is a drawn page (not blank).  Skipped where no
Chromium is installed (``apt-get install chromium``); ``RICL_SHOT=path.png`` keeps the screenshot to look at."""

import os
import shutil
import subprocess

import numpy as np
import pytest

from ricl.verify import report

BROWSER = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
pytestmark = pytest.mark.skipif(BROWSER is None, reason="no headless Chromium on this machine")


def _chromium(*args, timeout=120):
    return subprocess.run([BROWSER, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                           *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("shot") / "report"
    report.write(["ch2-ds"], out, workers=1)
    return out / "index.html"


def test_the_rendered_page_holds_captions_statements_and_thesis_numbers(page):
    r = _chromium("--dump-dom", page.as_uri())
    assert r.returncode == 0, r.stderr[-500:]
    dom = r.stdout
    assert dom.count("<figcaption>") == 3 and "Fig. 2.10" in dom
    assert "printed numbers beside ricl" in dom and "0.70x_d" in dom
    assert "what it asserts" in dom and "href=\"deviations.html\"" in dom


def test_the_screenshot_is_a_drawn_page(page, tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    r = _chromium(f"--screenshot={shot}", "--window-size=1280,4000", page.as_uri())
    assert r.returncode == 0 and shot.exists(), r.stderr[-500:]
    with Image.open(shot) as im:
        px = np.asarray(im.convert("L"), float)
    assert px.shape == (4000, 1280)
    assert px.std() > 10 and (px < 128).mean() > 0.01          # text and figures, not a blank page
    if os.environ.get("RICL_SHOT"):
        shutil.copy(shot, os.environ["RICL_SHOT"])
