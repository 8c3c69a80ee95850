"""Shared fixtures: paths to the bundled configs and small map builders."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "mission_configs"

# Hypothesis: no per-example deadline anywhere (a deadline is wall time, and a busy machine
# stretches any example past 200 ms); in CI (CI set, as .ci/run has it) the examples are
# derandomized, so a run is reproduced by running it again, and a failure prints its blob.
settings.register_profile("dev", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True, print_blob=True)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev")
)


@pytest.fixture
def thesis_configs() -> Path:
    """The folder of the thesis's environments."""
    return CONFIGS / "thesis"


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Keep the tests of a module that share a module-scoped fixture (the browser and its
    live run) on one xdist worker (``--dist loadgroup``), so the fixture is set up once, and
    hand out those groups first: the longest unit of work should not start last."""
    grouped = []
    for item in items:
        fixtures = getattr(item, "_fixtureinfo", None)
        defs = fixtures.name2fixturedefs.values() if fixtures is not None else ()
        if any(d and d[-1].scope == "module" for d in defs):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
            grouped.append(item)
    first = set(map(id, grouped))
    items[:] = grouped + [item for item in items if id(item) not in first]


@pytest.fixture(autouse=True)
def no_setpoint_leaves_the_fence(request: pytest.FixtureRequest) -> Iterator[None]:
    """After every test that kept its runs under ``tmp_path``: no non-finite setpoint and
    none outside the logged mission fence left the ground station (read from the tlogs)."""
    if "tmp_path" not in request.fixturenames:
        yield
        return
    tmp_path = request.getfixturevalue("tmp_path")  # torn down after this fixture
    yield
    from setpoint_audit import audit_tree

    bad = audit_tree(tmp_path)
    assert not bad, "setpoints that should never have been sent:\n" + "\n".join(bad[:10])
