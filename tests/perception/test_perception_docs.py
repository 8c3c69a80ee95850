"""docs/perception.md's ``[sensor]`` table is the schema: every key, its default and range."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from coopnav_mav.config.checks import RANGES
from coopnav_mav.perception.settings import SensorConfig

DOC = Path(__file__).resolve().parents[2] / "docs" / "perception.md"


def table() -> dict[str, tuple[str, str]]:
    """Key -> (default, range) of the table that starts with ``| key | default |``."""
    text = DOC.read_text(encoding="utf-8")
    body = text[text.index("| key | default | range | meaning |") :].split("\n\n")[0]
    rows = [line.split("|")[1:-1] for line in body.splitlines()[2:]]
    return {k.strip(" `"): (d.strip(" `"), r.strip()) for k, d, r, _ in rows}


def test_the_sensor_table_lists_every_key_with_its_default():
    documented = table()
    fields = {f.name: f.default for f in dataclasses.fields(SensorConfig)}
    assert set(documented) == set(fields)
    for key, default in fields.items():
        shown = f'"{default}"' if isinstance(default, str) else str(default)
        assert documented[key][0] == shown, key


def test_the_sensor_table_gives_each_numeric_range():
    documented = table()
    for key, rule in RANGES[SensorConfig].items():
        assert not isinstance(rule, tuple)
        low, high = (re.sub(r"\.0$", "", f"{v:g}") for v in (rule.low, rule.high))
        text = documented[key][1]
        assert low in text and (high in text or key == "seed"), (key, text)
