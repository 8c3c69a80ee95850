"""A real headless Chromium (Debian's, driven by selenium) for the view's tests; skipped with
the reason where the browser, its driver or selenium is missing."""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

BROWSER_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", "--window-size=1280,860")
SCREENSHOTS = os.environ.get("COOPNAV_VIEW_SCREENSHOTS")
"""A folder (docs/figures) to save the tests' screenshots in as view_*.png; unset: none."""

DOM_STATE = """
const q = (s) => document.querySelector(s);
const xy = (n) => [Number(n.dataset.x), Number(n.dataset.y)];
const step = q("#step");
return {
  connection: document.body.dataset.connection,
  index: Number(step.dataset.index), steps: Number(step.dataset.steps),
  path: JSON.parse(q("#path")?.dataset.cells ?? "[]"),
  trajectory: JSON.parse(q("#chosen")?.dataset.cells ?? "[]"),
  pois: [...document.querySelectorAll("circle.poi")].map(xy),
  known: [...document.querySelectorAll("rect.cell[data-known='1']")].map(xy),
  edges: document.querySelectorAll("polygon.edge").length,
  vehicles: Object.fromEntries([...document.querySelectorAll("g.vehicle")]
    .filter((g) => g.style.display !== "none")
    .map((g) => [g.dataset.name, {x: Number(g.dataset.x), y: Number(g.dataset.y),
                                 alt: Number(g.dataset.alt), mode: g.dataset.mode}])),
  status: q("#result").dataset.status ?? null,
  events: [...document.querySelectorAll("#events li")].map((li) => li.dataset.event),
};
"""


def _missing() -> str | None:
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e '.[test]')"
    for exe, package in (("chromium", "chromium"), ("chromedriver", "chromium-driver")):
        if shutil.which(exe) is None:
            return f"no {exe} on this machine (Debian: apt-get install {package})"
    return None


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """Headless Chromium with a fresh profile, driven through /usr/bin/chromedriver."""
    reason = _missing()
    if reason:
        pytest.skip(reason)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for flag in (*BROWSER_FLAGS, f"--user-data-dir={tmp_path_factory.mktemp('chromium')}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service(shutil.which("chromedriver")))
    yield driver
    driver.quit()


def dom_state(driver: Any) -> dict[str, Any]:
    """What the page shows, read from its DOM (step, path, POIs, known cells, vehicles...)."""
    return driver.execute_script(DOM_STATE)


def wait_for(driver: Any, condition: Callable[[dict[str, Any]], Any], what: str,
             timeout: float = 60.0) -> dict[str, Any]:
    """Poll the page's DOM state until ``condition`` holds (at most ``timeout`` s); it."""
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.support.ui import WebDriverWait

    def holds(d: Any) -> dict[str, Any] | bool:
        state = dom_state(d)
        return state if condition(state) else False

    try:
        return WebDriverWait(driver, timeout, poll_frequency=0.05).until(holds)
    except TimeoutException:
        pytest.fail(f"the page never showed {what}: {dom_state(driver)}")


def screenshot(driver: Any, name: str) -> None:
    """Save the page as ``view_<name>.png`` in ``$COOPNAV_VIEW_SCREENSHOTS`` if it is set."""
    if SCREENSHOTS:
        Path(SCREENSHOTS).mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(Path(SCREENSHOTS) / f"view_{name}.png"))
