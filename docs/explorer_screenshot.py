"""Screenshot of an explorer page for the README, taken in headless Chromium.

    python docs/explorer_screenshot.py results/explorer/guided-cubic.html docs/explorer.png

Needs Debian's chromium and chromium-driver and the Python package selenium (the [test]
extra). The first score is set to 70 % of the way to its training maximum, the second to
60 % of the way to its minimum, so the picture shows the jaw open and the lips moved; the
PNG is reduced to 64 colours to keep it small.
"""

from __future__ import annotations

import argparse
import io
import shutil
import tempfile
from pathlib import Path

from PIL import Image
from selenium import webdriver
from selenium.webdriver.chrome.service import Service

CHROMIUM_ARGUMENTS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("page", type=Path, help="an explorer page, results/explorer/{model}.html")
    parser.add_argument("output", type=Path, help="the PNG to write")
    parser.add_argument("--size", default="1240,400", help="viewport width,height in pixels, the height grown to fit the page (default: %(default)s)")
    arguments = parser.parse_args(argv)
    profile = tempfile.mkdtemp(prefix="gnome-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for argument in [*CHROMIUM_ARGUMENTS, f"--window-size={arguments.size}", f"--user-data-dir={profile}"]:
        options.add_argument(argument)
    browser = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    try:
        browser.get(arguments.page.resolve().as_uri())
        browser.execute_script(
            """
            const model = JSON.parse(document.getElementById('gnome-model').textContent);
            const scores = model.components.map(() => 0);
            const c = model.components;
            scores[0] = 0.7 * c[0].score_max;
            if (c.length > 1) scores[1] = 0.6 * c[1].score_min;
            window.gnomeExplorer.setScores(scores);
            """
        )
        # Grow the window until the viewport holds the whole page (the window has a frame).
        width, height = (int(n) for n in arguments.size.split(","))
        inner = browser.execute_script("return [window.innerHeight, document.documentElement.scrollHeight]")
        browser.set_window_size(width, browser.get_window_size()["height"] + max(inner[1], height) - inner[0])
        image = Image.open(io.BytesIO(browser.get_screenshot_as_png())).convert("RGB")
    finally:
        browser.quit()
        shutil.rmtree(profile, ignore_errors=True)
    image.quantize(colors=64).save(arguments.output, optimize=True)
    print(f"{arguments.output}: {image.size[0]} x {image.size[1]}, {arguments.output.stat().st_size} bytes")


if __name__ == "__main__":
    main()
