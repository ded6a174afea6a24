"""The documentation site builds strictly, and its results page works in a real browser.

The browser test drives Debian's ``chromium`` through its ``chromedriver`` (nothing is downloaded):
the page loads without console errors, every figure loads, clicking a column sorts the rows and
a filter hides the other tracks. Without chromium it is skipped, unless ``EVCORRIDOR_BROWSER``
is ``required`` (CI sets it, after installing the packages).
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
import sys
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from evcorridor.envs.docs import page_name
from evcorridor.envs.registration import ENV_IDS
from evcorridor.leaderboard.page import results_page

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")


def test_the_results_page_has_a_row_per_controller_and_scenario() -> None:
    page = results_page(ROOT / "leaderboards")
    tracks = [json.loads(p.read_text()) for p in sorted((ROOT / "leaderboards").glob("*.json"))]
    tracks = [t for t in tracks if "controllers" in t]
    expected = sum(len(c["scenarios"]) for t in tracks for c in t["controllers"])
    assert page.count("<tr data-track=") == expected
    for t in tracks:
        assert f"figures/{t['track']}-pareto.png" in page


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    out = tmp_path_factory.mktemp("site")
    run = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"), "--site-dir", str(out)],
        capture_output=True, text=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    return out


def test_the_site_builds_strictly_with_every_page(site: Path) -> None:
    for page in ("index", "results", "api", "learning", "leaderboard", "environments"):
        assert (site / ("index.html" if page == "index" else f"{page}/index.html")).is_file(), page
    for env_id in ENV_IDS:  # a page per env, with the frame it draws
        name = page_name(env_id)
        assert (site / "environments" / name / "index.html").is_file(), name
        assert (site / "environments" / f"{name}.png").stat().st_size > 1000, name
    for tutorial in (ROOT / "docs" / "tutorials").glob("*.md"):
        assert (site / "tutorials" / tutorial.stem / "index.html").is_file(), tutorial.name


@pytest.fixture(scope="module")
def browser(site: Path):
    if not (CHROMIUM and CHROMEDRIVER):
        if os.environ.get("EVCORRIDOR_BROWSER") == "required":
            pytest.fail("EVCORRIDOR_BROWSER=required but chromium/chromedriver are not installed")
        pytest.skip("no chromium and chromedriver (Debian: apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver")
    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(_QuietHandler, directory=str(site)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=options, service=webdriver.ChromeService(executable_path=CHROMEDRIVER))
    driver.get(f"http://127.0.0.1:{server.server_address[1]}/results/")
    yield driver
    driver.quit()
    server.shutdown()


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:  # noqa: ARG002 (the server's request log would flood the test output)
        return


def _visible_rows(driver) -> list:
    return [r for r in driver.find_elements("css selector", "table.evc-results tbody tr") if r.is_displayed()]


def test_the_results_page_loads_without_console_errors_and_with_every_figure(browser) -> None:
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors
    images = browser.find_elements("css selector", "article img")
    assert len(images) >= 3 * 5  # three figures per track
    broken = [i.get_attribute("src") for i in images if not browser.execute_script(
        "return arguments[0].complete && arguments[0].naturalWidth > 0", i)]  # fmt: skip
    assert not broken, broken


def test_sorting_by_ambulance_response_time_reorders_the_rows(browser) -> None:
    header = next(h for h in browser.find_elements("css selector", "table.evc-results th") if "ambulance" in h.text)
    column = [h.text for h in browser.find_elements("css selector", "table.evc-results th")].index(header.text)

    def values() -> list[float]:
        cells = browser.execute_script(
            "return Array.from(document.querySelectorAll('table.evc-results tbody tr'))"
            ".map(r => parseFloat(r.cells[arguments[0]].dataset.value))", column,
        )  # fmt: skip
        return [v for v in cells if v == v]  # NaN (a missing value) sorts last

    before = values()
    assert before != sorted(before)  # as rendered: by track, then controller
    header.click()
    assert values() == sorted(before)
    header.click()
    assert values() == sorted(before, reverse=True)


def test_filtering_by_track_hides_the_other_tracks(browser) -> None:
    from selenium.webdriver.support.ui import Select

    total = len(_visible_rows(browser))
    track = Select(browser.find_element("css selector", "select.evc-filter[data-key='track']"))
    track.select_by_value("corridor")
    shown = _visible_rows(browser)
    assert 0 < len(shown) < total
    assert {r.get_attribute("data-track") for r in shown} == {"corridor"}
    level = Select(browser.find_element("css selector", "select.evc-filter[data-key='level']"))
    level.select_by_value("1")
    assert {r.get_attribute("data-level") for r in _visible_rows(browser)} == {"1"}
    track.select_by_value("")
    level.select_by_value("")
    assert len(_visible_rows(browser)) == total


def test_every_env_page_shows_its_frame_without_console_errors(browser) -> None:  # (last: it leaves the results page)
    root = browser.current_url.rsplit("/results/", 1)[0]
    for env_id in ENV_IDS:
        browser.get(f"{root}/environments/{page_name(env_id)}/")
        (frame,) = [i for i in browser.find_elements("css selector", "article img") if i.get_attribute("alt")]
        assert browser.execute_script("return arguments[0].complete && arguments[0].naturalWidth > 0", frame), env_id
        assert env_id in browser.find_element("css selector", "article h1").text
        errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
        assert not errors, (env_id, errors)
