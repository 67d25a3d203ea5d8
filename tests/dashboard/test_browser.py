"""The dashboard in a real browser (Debian's Chromium, driven by Playwright): submit, watch a
job progress live, cancel it, open a run page (plots, zoom at full resolution, the tank
animation), compare two runs, a sweep's table linking its cases, a malformed upload, the
login, and the page reconnecting when the service is restarted under it.

Skipped where Chromium or Playwright is missing, except under ``CI=true`` (``.ci/run``
installs Chromium): there they must run.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import REPO
from tests.dashboard.conftest import Served, serving

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
"""Headless, as root in CI containers, and no calls home (the machine has no network)."""

SMOKE = (REPO / "scenarios" / "smoke.yaml").read_text()
LONG = SMOKE.replace("stop_time_s: 6.0", "stop_time_s: 300.0").replace("name: smoke", "name: long")
FULLER = SMOKE.replace("fill: 0.5", "fill: 0.7").replace("name: smoke", "name: smoke_fill70")
BAD = "name: bad\nstop_time_s: -2\n"


def _browser_or_skip() -> str:
    why = None
    try:
        import playwright  # noqa: F401
    except ImportError:
        why = "Playwright is not installed (pip install '.[test]')"
    if why is None and not Path(CHROMIUM).exists():
        why = "Chromium is not installed (apt-get install chromium)"
    if why is not None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"{why}: the browser tests must run under CI=true")
        pytest.skip(why)
    return CHROMIUM


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    """A service with the dashboard whose jobs root holds the smoke scenario and a finished sweep."""
    _browser_or_skip()
    root = tmp_path_factory.mktemp("jobs_root")
    (root / "scenarios" / "sweeps").mkdir(parents=True)
    shutil.copy(REPO / "scenarios" / "smoke.yaml", root / "scenarios" / "smoke.yaml")
    shutil.copy(REPO / "scenarios" / "sweeps" / "smoke_sweep.yaml", root / "scenarios" / "sweeps" / "smoke_sweep.yaml")
    sweep = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep",
                            str(root / "scenarios" / "sweeps" / "smoke_sweep.yaml"),
                            "--out", str(root / "sweeps" / "smoke_sweep"), "--workers", "1"],
                           cwd=root, capture_output=True, text=True, timeout=300)
    assert sweep.returncode == 0, sweep.stderr
    with serving(tmp_path_factory, root) as s:
        yield s


@pytest.fixture(scope="module")
def browser(site: Served) -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=_browser_or_skip(), args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture()
def page(browser, site: Served) -> Iterator[object]:  # type: ignore[no-untyped-def]
    ctx = browser.new_context(viewport={"width": 1300, "height": 900}, accept_downloads=True)
    pg = ctx.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(f"{site.url}/login?token={site.token}")
    pg.wait_for_selector("#conn[data-state=live]", timeout=15000)
    yield pg
    ctx.close()
    assert not errors, errors


def _until(check, timeout_s: float = 15.0, what: str = "") -> None:  # type: ignore[no-untyped-def]
    """Poll ``check()`` from Python (the page's CSP forbids Playwright's evaluated predicates)."""
    deadline = time.monotonic() + timeout_s
    while not check():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what or check}")
        time.sleep(0.05)


def _upload(pg, tmp_path: Path, name: str, text: str) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / name
    f.write_text(text)
    pg.set_input_files("#upload", str(f))
    pg.click("#submit-upload")


def _job_of(pg, name: str) -> str:  # type: ignore[no-untyped-def]
    ok = pg.locator("#submit-ok")
    _until(lambda: ok.is_visible() and f"submitted {name} as job" in (ok.text_content() or ""),
           what=f"{name} submitted")
    return (ok.text_content() or "").rsplit(" ", 1)[1]


def test_watch_a_job_progress_live_and_cancel_it(page, site: Served, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    _upload(page, tmp_path, "long.yaml", LONG)
    job = _job_of(page, "long")
    row = f"tr[data-job='{job}']"
    page.wait_for_selector(f"{row}[data-state=running]", timeout=30000)
    progress = page.locator(f"{row} .progress")
    _until(lambda: "real time" in (progress.text_content() or ""), what="a progress line")
    first = progress.text_content() or ""
    _until(lambda: progress.text_content() != first, what="the progress to move")
    t0, t1 = (float(s.split("/")[0]) for s in (first, progress.text_content() or ""))
    assert t1 > t0  # pushed by the server while the page sat still
    page.click(f"{row} button.cancel")
    page.wait_for_selector(f"{row}[data-state=cancelled]", timeout=20000)


def test_run_page_plots_zoom_and_animation(page, site: Served) -> None:  # type: ignore[no-untyped-def]
    page.select_option("#scenario", "scenarios/smoke.yaml")
    page.click("#submit-scenario")
    job = _job_of(page, "smoke")
    page.wait_for_selector(f"tr[data-job='{job}'][data-state=complete] a.open", timeout=60000)
    page.click(f"tr[data-job='{job}'] a.open")
    page.wait_for_selector("body[data-loaded='1']", timeout=20000)
    load_ms = page.evaluate("performance.now()")
    print(f"run page of the smoke run loaded in {load_ms:.0f} ms (navigation start to data on screen)")
    assert page.locator("#plot canvas").count() >= 1
    assert int(page.get_attribute("#plot", "data-points") or 0) > 100
    assert "liquid_Mx_Nm" in (page.text_content("#plot .u-legend") or "")
    assert page.locator("#expect td.pass").count() >= 1 and page.locator("#metrics tr").count() > 20
    assert page.locator("#files a", has_text="timeseries.h5").count() == 1
    # another signal picked: the plot is rebuilt with it alone
    page.select_option("#signals", ["LTR_trailer"])
    _until(lambda: page.get_attribute("#plot", "data-series") == "1", what="the plot rebuilt")
    assert "LTR_trailer" in (page.text_content("#plot .u-legend") or "")
    # zoom: drag over 1 s of the plot; the range is fetched again, every sample of it
    over = page.locator("#plot .u-over").bounding_box()
    assert over is not None
    page.mouse.move(over["x"] + 0.40 * over["width"], over["y"] + 0.5 * over["height"])
    page.mouse.down()
    page.mouse.move(over["x"] + 0.55 * over["width"], over["y"] + 0.5 * over["height"], steps=5)
    page.mouse.up()
    _until(lambda: int(page.get_attribute("#plot", "data-points") or 10**6) < 200, what="the zoomed range fetched")
    lo, hi = (float(v) for v in (page.get_attribute("#plot", "data-range") or "").split(","))
    assert 0.5 < hi - lo < 1.5
    page.click("#pan-right")  # half a view later, fetched again
    _until(lambda: (page.get_attribute("#plot", "data-range") or "").split(",")[0] != f"{lo:.3f}", what="the pan")
    lo2, hi2 = (float(v) for v in (page.get_attribute("#plot", "data-range") or "").split(","))
    assert lo2 == pytest.approx(lo + (hi - lo) / 2, abs=2e-3) and hi2 - lo2 == pytest.approx(hi - lo, abs=2e-3)
    # moving over the plot moved the animation to the time under the cursor; it plays from there
    assert page.get_attribute("#tank", "data-surface") == "plane"  # no recorded surface: the equivalent plane
    f0 = int(page.get_attribute("#tank", "data-frame") or 0)
    assert f0 > 0 and abs(float(page.text_content("#anim-t") or 0) - f0 / 25.0) < 1e-6
    page.click("#play")
    _until(lambda: int(page.get_attribute("#tank", "data-frame") or 0) > f0 + 10, what="the animation to play")
    with page.expect_download() as dl:
        page.click("#files a:has-text('metrics.json')")
    assert dl.value.suggested_filename.endswith("metrics.json")


def test_the_animation_draws_a_recorded_free_surface(page, site: Served, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    _upload(page, tmp_path, "smoke_surface.yaml", SMOKE + "\noutputs:\n  surface_rate_Hz: 50\n")
    job = _job_of(page, "smoke_surface")
    page.wait_for_selector(f"tr[data-job='{job}'][data-state=complete] a.open", timeout=60000)
    page.click(f"tr[data-job='{job}'] a.open")
    page.wait_for_selector("body[data-loaded='1']", timeout=20000)
    assert page.get_attribute("#tank", "data-surface") == "recorded"
    page.click("#play")
    _until(lambda: int(page.get_attribute("#tank", "data-frame") or 0) > 10, what="the animation to play")


def test_compare_two_runs(page, site: Served, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    jobs = []
    for name, text in (("smoke", SMOKE), ("smoke_fill70", FULLER)):
        _upload(page, tmp_path, f"{name}.yaml", text)
        jobs.append(_job_of(page, name))
        page.wait_for_selector(f"tr[data-job='{jobs[-1]}'][data-state=complete]", timeout=60000)
    for j in jobs:
        page.check(f"input[data-job='{j}']")
    page.click("#compare")
    page.wait_for_selector("body[data-loaded='1']", timeout=20000)
    assert page.locator("#metrics th", has_text="Δ vs").count() == 1
    diff = page.text_content("tr[data-metric='peak_liquid_Mx_Nm'] td.diff") or ""
    assert diff not in ("", "0") and "%" in diff  # a fuller tank moves differently
    assert page.get_attribute("#plot", "data-series") == "2"


def test_sweep_table_links_each_case_to_its_run_page(page, site: Served) -> None:  # type: ignore[no-untyped-def]
    page.click("nav a:has-text('Sweeps')")
    page.click("a:has-text('smoke_sweep')")
    page.wait_for_selector("body[data-loaded='1']")
    assert page.locator("#rows tbody tr").count() == 6
    assert page.locator("#sweep-plot:not([hidden])").count() == 1
    page.click("#rows a.case >> nth=2")
    page.wait_for_selector("body[data-loaded='1']", timeout=20000)
    assert "complete" in (page.text_content("#status") or "") and page.locator("#plot canvas").count() >= 1


def test_a_malformed_upload_is_explained(page, site: Served, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    _upload(page, tmp_path, "bad.yaml", BAD)
    page.wait_for_selector("#submit-error:not([hidden])")
    msg = page.text_content("#submit-error") or ""
    assert "bad.yaml:2: stop_time_s:" in msg and "Traceback" not in msg


def test_without_the_token_the_browser_gets_the_login(browser, site: Served) -> None:  # type: ignore[no-untyped-def]
    ctx = browser.new_context()
    pg = ctx.new_page()
    pg.goto(site.url + "/")
    assert pg.url.endswith("/login") and pg.locator("input[name=token]").count() == 1
    pg.fill("input[name=token]", "wrong-token")
    pg.click("#login")
    assert "not the service" in (pg.text_content("#login-error") or "")
    pg.fill("input[name=token]", site.token)
    pg.click("#login")
    pg.wait_for_selector("#conn[data-state=live]", timeout=15000)
    ctx.close()


def test_the_page_reconnects_when_the_service_restarts(page, site: Served) -> None:  # type: ignore[no-untyped-def]
    site.stop()
    page.wait_for_selector("#conn[data-state=down]", timeout=15000)
    site.start()
    page.wait_for_selector("#conn[data-state=live]", timeout=30000)
    status, r = site.json("/api/submit", {"scenario": "scenarios/smoke.yaml"})  # from outside the page
    assert status == 200
    page.wait_for_selector(f"tr[data-job='{r['job']['id']}']", timeout=15000)  # shown live
    time.sleep(0.1)
