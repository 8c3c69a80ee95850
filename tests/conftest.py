"""Shared fixtures: paths to the bundled configs and small map builders."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "mission_configs"


@pytest.fixture
def thesis_configs() -> Path:
    """The folder of the thesis's environments."""
    return CONFIGS / "thesis"
