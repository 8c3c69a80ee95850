"""Import contracts between the layers (docs/design.md, "Layout"): the pure core, the
records and the mocks never reach up into the link, the MAVLink stacks or coopnav_mav.

Two checks per contract: the source's import statements, wherever they are (a function's
lazy import counts, since it runs on some path), and what a fresh interpreter has loaded
after doing that layer's work (what a user waits for)."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections.abc import Collection
from pathlib import Path

import pytest
from simulated_log import simulated_log, write_log

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "coopnav_mav"
MAVLINK_STACKS = ("pymavlink", "mavsdk")

CORE = [
    *sorted((PKG / "grid").glob("*.py")),
    *sorted((PKG / "planning").glob("*.py")),
    PKG / "sim.py",
    *sorted((PKG / "config").glob("*.py")),
    PKG / "geometry.py",
    PKG / "errors.py",
    PKG / "clock.py",
    *sorted((PKG / "perception").glob("*.py")),
]
PURE_GROUND = [
    PKG / "mission" / f for f in ("frames.py", "geo.py", "separation.py", "preflight.py")
]
"""The ground station's pure parts: grid <-> NED <-> WGS-84, the altitudes, separation, the
preflight checks."""
RECORDS = [PKG / "logs" / f for f in ("fields.py", "events.py", "records.py", "jsonl.py")]
MOCKS = sorted((ROOT / "mock_vehicles").glob("*.py"))

CORE_MAY_USE = {
    # config checks a config's flight fields with the pure geometry and the URL syntax
    "coopnav_mav.mission.frames",
    "coopnav_mav.mavlink.urls",
}


def imports(path: Path) -> set[str]:
    """Every absolute module an import statement of ``path`` names (``from a import b``
    names ``a`` and ``a.b``, which may be a submodule)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names |= {f"{node.module}.{a.name}" for a in node.names}
    return names


def reaching(
    paths: list[Path], forbidden: Collection[str], allowed: Collection[str] = ()
) -> list[str]:
    """``file: module`` for each import of a forbidden package (or its submodules)."""
    return [
        f"{p.relative_to(ROOT)}: {name}"
        for p in paths
        for name in sorted(imports(p))
        if within(name, forbidden) and not within(name, allowed)
    ]


def within(name: str, packages: Collection[str]) -> bool:
    """Whether module ``name`` is one of ``packages`` or inside one."""
    return any(name == p or name.startswith(p + ".") for p in packages)


def loaded_after(code: str) -> list[str]:
    """The modules a fresh interpreter has loaded after running ``code``."""
    script = f"import json, sys\n{code}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", script],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    return json.loads(out.splitlines()[-1])


def under(modules: list[str], *packages: str) -> list[str]:
    """The modules of ``modules`` in one of ``packages``."""
    return [m for m in modules if within(m, packages)]


def test_the_core_imports_no_link_mission_or_records():
    up = ("coopnav_mav.mavlink", "coopnav_mav.mission", "coopnav_mav.logs", "coopnav_mav.cli")
    assert reaching(CORE, (*MAVLINK_STACKS, *up), CORE_MAY_USE) == []


def test_the_geometry_of_frames_and_fences_imports_no_link():
    up = ("coopnav_mav.mavlink", "coopnav_mav.mission")
    itself = [f"coopnav_mav.mission.{p.stem}" for p in PURE_GROUND]
    assert reaching([PKG / "geometry.py", *PURE_GROUND], (*MAVLINK_STACKS, *up), itself) == []


def test_the_records_import_no_link_and_the_tlog_reader_loads_pymavlink_only_to_read():
    up = ("coopnav_mav.mavlink", "coopnav_mav.mission")
    assert reaching(RECORDS, (*MAVLINK_STACKS, *up)) == []
    tlog = ast.parse((PKG / "logs" / "tlog.py").read_text())
    top_level = [n for n in tlog.body if isinstance(n, ast.Import | ast.ImportFrom)]
    assert not [n for n in top_level if "pymavlink" in ast.unparse(n)]


def test_the_mocks_import_nothing_of_coopnav_mav():
    assert reaching(MOCKS, ("coopnav_mav",)) == []


def test_a_simulated_mission_and_its_flight_checks_load_no_mavlink_stack():
    modules = loaded_after(
        "from coopnav_mav.config import load_config, check_ceiling\n"
        "from coopnav_mav.sim import simulate\n"
        "config = load_config('mission_configs/thesis/complex_01.toml')\n"
        "check_ceiling(config)\n"
        "assert simulate(config).reached"
    )
    assert under(modules, *MAVLINK_STACKS, "coopnav_mav.mavlink", "coopnav_mav.logs") == []
    assert under(modules, "coopnav_mav.mission") == [
        "coopnav_mav.mission",
        "coopnav_mav.mission.frames",
        "coopnav_mav.mission.geo",
    ]


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    """A run directory with a mission log (no tlogs), as the simulator would fly it."""
    from coopnav_mav.config import load_config

    config = load_config(ROOT / "mission_configs" / "thesis" / "complex_01.toml")
    write_log(tmp_path / "mission.jsonl", simulated_log(config))
    return tmp_path


def test_reading_the_logs_loads_no_mavlink_stack(run_dir: Path):
    modules = loaded_after(
        "from coopnav_mav.logs import read_records\n"
        f"records, _ = read_records({str(run_dir / 'mission.jsonl')!r})\n"
        "assert records"
    )
    assert under(modules, *MAVLINK_STACKS, "coopnav_mav.mavlink", "coopnav_mav.mission") == []


def test_coopnav_report_and_the_replayed_view_load_no_mavlink_stack(run_dir: Path):
    modules = loaded_after(
        "import contextlib, io, time, urllib.request\n"
        "from coopnav_mav.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        f"    assert main(['report', {str(run_dir)!r}]) == 0\n"
        "assert 'complex_01' in out.getvalue(), out.getvalue()\n"
        "from coopnav_mav.view.live import replay_view\n"
        f"with replay_view({str(run_dir)!r}) as view:\n"
        "    deadline = time.monotonic() + 30\n"
        "    while view.model.summary is None and time.monotonic() < deadline:\n"
        "        time.sleep(0.02)\n"
        "    assert view.model.summary is not None\n"
        "    assert urllib.request.urlopen(view.url, timeout=10).status == 200"
    )
    assert under(modules, *MAVLINK_STACKS, "coopnav_mav.mavlink") == []


def test_the_mocks_load_nothing_of_coopnav_mav():
    modules = loaded_after(
        "import mock_vehicles, mock_vehicles.cli\n"
        "import pkgutil, importlib\n"
        "for m in pkgutil.iter_modules(mock_vehicles.__path__):\n"
        "    importlib.import_module('mock_vehicles.' + m.name)"
    )
    assert "mock_vehicles.signing" in modules
    assert under(modules, "coopnav_mav") == []
