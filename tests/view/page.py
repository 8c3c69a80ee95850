"""Reading the live view's page in the browser: its DOM state, waiting on it, screenshots."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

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


def dom_state(driver: Any) -> dict[str, Any]:
    """What the page shows, read from its DOM (step, path, POIs, known cells, vehicles...)."""
    return driver.execute_script(DOM_STATE)


def wait_for(
    driver: Any, condition: Callable[[dict[str, Any]], Any], what: str, timeout: float = 60.0
) -> dict[str, Any]:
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
