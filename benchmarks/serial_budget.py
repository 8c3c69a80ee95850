"""Telemetry-radio budget: bytes per second per vehicle a flown mission receives and sends,
over a network link and over serial devices (pseudo-terminal radios in front of the mock
vehicles), from each vehicle's .tlog between its first and last setpoint.

A 57600-baud serial port carries 5760 bytes/s each way (8N1); two vehicles on one radio
share that, and a SiK radio's air link (TDM, error correction) leaves about half of it.

    python benchmarks/serial_budget.py                 # pymavlink and MAVSDK, speedup 5
    python benchmarks/serial_budget.py --backend pymavlink --speedup 1
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import tempfile
from pathlib import Path

from coopnav_mav.config import MissionConfig, load_config
from coopnav_mav.logs import traffic
from coopnav_mav.mission.mocks import mock_params
from coopnav_mav.mission.run import run_mission
from mock_vehicles import Fleet, free_udp_port_block
from mock_vehicles.radio import SerialRadio

CONFIG = Path(__file__).resolve().parent.parent / "mission_configs" / "thesis" / "complex_01.toml"
RADIO_BYTES_PER_S = 57600 / 10


def fly(config: MissionConfig, backend: str, speedup: float, serial: bool, logs: Path) -> Path:
    """Fly ``config`` against two mocks, over pty radios if ``serial``; the run directory."""
    port = free_udp_port_block(2)
    with contextlib.ExitStack() as stack:
        fleet = stack.enter_context(
            Fleet(
                count=2,
                speedup=speedup,
                base_port=port,
                home=config.world.home,
                max_speed_h=config.world.speed_m_s,
                params=mock_params("px4", speedup),
            )
        )
        urls = list(fleet.client_urls)
        if serial:
            urls = [f"{stack.enter_context(SerialRadio(port + i)).device},57600" for i in (0, 1)]
        v = config.vehicles
        low, high = (
            dataclasses.replace(c, url=u, backend=backend)
            for c, u in zip((v.low, v.high), urls, strict=True)
        )
        flown = config.replace(vehicles=dataclasses.replace(v, low=low, high=high))
        return Path(run_mission(flown, log_dir=logs, speedup=speedup)["run_dir"])


def main() -> None:
    """Fly each link kind and backend; print the bytes per second of vehicle time."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--backend", action="append", choices=("pymavlink", "mavsdk"))
    p.add_argument("--speedup", type=float, default=5.0)
    args = p.parse_args()
    config = load_config(CONFIG).replace(radius=5)
    print(f"{CONFIG.stem}, r = 5, PX4 mocks at speedup {args.speedup:g}; bytes per second of")
    print("vehicle time per vehicle between its first and last setpoint (57600 baud: 5760/s)")
    with tempfile.TemporaryDirectory() as tmp:
        for backend in args.backend or ["pymavlink", "mavsdk"]:
            for serial in (False, True):
                run = fly(config, backend, args.speedup, serial, Path(tmp))
                kind = "serial " if serial else "network"
                for sysid, role in ((1, "low"), (2, "high")):
                    t = traffic(run / f"{role}.tlog", sysid)
                    received, sent = t.per_second(args.speedup)
                    top = ", ".join(
                        f"{k} {v / (t.seconds * args.speedup):.0f}"
                        for k, v in (t.received + t.sent).most_common(4)
                    )
                    print(
                        f"{backend:9} {kind} {role:4}: in {received:6.0f} B/s, out {sent:5.0f}"
                        f" B/s, {100 * (received + sent) / RADIO_BYTES_PER_S:4.1f} % of one "
                        f"radio's two ways ({top})"
                    )


if __name__ == "__main__":
    main()
