"""Headless Chromium for ``tokf-view``'s browser test, benchmark and screenshots.

Debian's ``chromium`` and ``chromium-driver`` (``make test`` installs them), driven with Selenium
(the ``dev`` extra). Nothing is downloaded: the browser and the driver are the ones installed,
found on ``PATH`` or named by ``TOKF_CHROMIUM`` / ``TOKF_CHROMEDRIVER``, and Selenium's own
manager is kept offline.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
DRIVERS = ("chromedriver",)


def find_chromium() -> tuple[str, str] | None:
    """``(browser, driver)`` executables, or None where either is missing."""
    found = []
    for variable, names in (("TOKF_CHROMIUM", BROWSERS), ("TOKF_CHROMEDRIVER", DRIVERS)):
        named = os.environ.get(variable)
        candidates = [named] if named else names
        found.append(next((path for name in candidates if (path := shutil.which(name))), None))
    browser, driver = found
    return (browser, driver) if browser and driver else None


def missing_reason() -> str | None:
    """Why no browser test can run here (None where one can)."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e '.[dev]')"
    if find_chromium() is None:
        return (
            "no headless Chromium here (apt-get install chromium chromium-driver; "
            "make test installs them)"
        )
    return None


@contextmanager
def headless_chromium(width: int = 1000, height: int = 760) -> Iterator:
    """A Selenium driver of headless Chromium with a ``width`` x ``height`` window, closed on
    exit. Raises RuntimeError (with :func:`missing_reason`) where none can start."""
    reason = missing_reason()
    if reason:
        raise RuntimeError(reason)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    os.environ.setdefault("SE_OFFLINE", "true")  # Selenium Manager: never fetch a driver
    browser, driver_path = find_chromium()
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for argument in (
        "--headless=new",
        "--no-sandbox",
        "--disable-dev-shm-usage",
        "--disable-gpu",
        "--hide-scrollbars",
        "--force-device-scale-factor=1",
        f"--window-size={width},{height}",
    ):
        options.add_argument(argument)
    driver = webdriver.Chrome(options=options, service=Service(driver_path))
    try:
        driver.set_script_timeout(120)
        yield driver
    finally:
        driver.quit()


def open_view(driver, page: str | Path, timeout_s: float = 120.0) -> dict:
    """Load a ``tokf-view`` page and wait until it is ready; returns ``{"load_ms", "error"}``."""
    driver.get(Path(page).resolve().as_uri())
    result = driver.execute_async_script(
        """
        const done = arguments[arguments.length - 1], limit = arguments[0];
        const started = performance.now();
        (function wait() {
          const v = window.tokfView;
          if (v && (v.ready || v.error)) return done({load_ms: v.loadMs || null, error: v.error});
          if (performance.now() - started > limit) return done({load_ms: null, error: "timeout"});
          setTimeout(wait, 20);
        })();
        """,
        timeout_s * 1000,
    )
    if result.get("error"):
        raise RuntimeError(f"{page}: the page did not open: {result['error']}")
    return result


def next_frames(driver, count: int = 2) -> None:
    """Wait ``count`` animation frames (what was drawn is on screen after it)."""
    driver.execute_async_script(
        """
        const done = arguments[arguments.length - 1];
        let left = arguments[0];
        (function tick() { if (left-- <= 0) return done(true); requestAnimationFrame(tick); })();
        """,
        count,
    )


def screenshot_view(
    page: str | Path,
    out_png: str | Path,
    step: int = 0,
    follow: int | None = None,
    width: int = 1000,
    height: int = 780,
) -> Path:
    """A PNG of a ``tokf-view`` page at ``step``, following robot ``follow`` (as the README's
    ``docs/images/view.png`` was taken)."""
    with headless_chromium(width, height) as driver:
        open_view(driver, page)
        driver.execute_script(
            "const v = tokfView; v.seek(arguments[0]); v.follow(arguments[1]); v.render();",
            step,
            -1 if follow is None else follow,
        )
        next_frames(driver, 3)
        out_png = Path(out_png)
        out_png.parent.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(out_png))
    return out_png
