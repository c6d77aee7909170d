"""Take docs/img/live_view.png: the page of `lateralline track --view` in headless Chromium after a 20 s stream.

    python scripts/live_view_screenshot.py [docs/img/live_view.png]

The chapter-4 Joukowski robot (default scenario, default 141 x 71 field grid)
rotating +-5 deg at 0.2 Hz in a 0.3 m/s stream, four sensors with 10 % noise,
streamed up to t = 16.25 s (alpha at its +5 deg peak); sensor 3 gives no
reading from t = 8 s to 9 s (the health flag shows ``missing:3``).  The samples go through the same :class:`LiveView` that
``track --view`` starts; Chromium is Debian's (/usr/bin/chromium), driven by
Playwright for Python (``pip install playwright``; no browser download).
"""

from __future__ import annotations

import sys
from types import SimpleNamespace

import numpy as np

from lateralline import load_scenario
from lateralline.estimation import Estimator
from lateralline.studies import run_estimation_study
from lateralline.viz.live_view import LiveView

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]


def main(out="docs/img/live_view.png"):
    from playwright.sync_api import sync_playwright

    study = run_estimation_study(load_scenario("joukowski", ["motion.duration_s=20"]))
    run, est = study.run, Estimator(study.model)
    pressures = run.pressures.copy()
    pressures[(run.times >= 8.0) & (run.times < 9.0), 2] = np.nan
    with LiveView(study.model, port=0) as view, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 760})
        page.goto(view.url)
        shown = run.times <= 16.25 + 1e-9
        for t, p in zip(run.times[shown], pressures[shown]):
            view.write(SimpleNamespace(t=t, pressures=p), est.update(t, p))
        page.wait_for_function(f"() => document.getElementById('count').textContent === '{shown.sum()}'", timeout=120_000)
        page.screenshot(path=out)
        browser.close()
    print(f"wrote {out}: {shown.sum()} samples, {study.model.field_x.size} x {study.model.field_y.size} field grid")


if __name__ == "__main__":
    main(*sys.argv[1:])
