"""The bundled mock vehicles a run starts when it is given no URLs, and their failsafe timing."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from coopnav_mav.config import ConfigError, MissionConfig
from coopnav_mav.mavlink import Autopilot, flavour_of
from coopnav_mav.mission.connect import signing_key

JITTER_TOLERANCE_S = 0.5
"""Wall seconds of host scheduling jitter the bundled mocks' link-loss failsafes tolerate."""


GROUND_WAIT_S = 2.0
"""Wall seconds an armed mock waits on the ground for its take-off before it disarms."""


def mock_params(autopilot: str, speedup: float) -> dict[str, float]:
    """Failsafe timeouts for mocks at ``speedup``: at least ``JITTER_TOLERANCE_S`` of wall
    time, so a busy host does not trip PX4's offboard loss (1 s of vehicle time is 20 ms of
    wall time at speedup 50) or ArduPilot's GCS failsafe; and the disarm-on-the-ground
    delays (10 s of vehicle time by default) stretched to ``GROUND_WAIT_S`` of wall time
    (the parameters: :meth:`Flavour.failsafe_params`)."""
    return flavour_of(Autopilot(autopilot)).failsafe_params(
        JITTER_TOLERANCE_S * speedup, GROUND_WAIT_S * speedup
    )


MOCK_PARAM_FIELDS = {"speed_h": "[world] speed_m_s"}
"""The mock parameter roles a config field sets, by the field's name in a TOML file: the
mocks refuse a value out of the parameter's range, as a real autopilot refuses the
PARAM_SET, and that refusal is a config error naming the field."""


@contextlib.contextmanager
def bundled_mocks(config: MissionConfig) -> Iterator[list[str]]:
    """Start two mock vehicles (low = sysid 1, high = sysid 2) cruising at ``[world]
    speed_m_s``, with its ``accel_m_s2`` and ``position_noise_m``; their client URLs."""
    from mock_vehicles import Fleet, ParamRangeError, free_udp_port_block

    autopilot, speedup = config.vehicles.autopilot, config.ground_station.speedup
    world = config.world
    try:
        fleet = Fleet(
            count=2,
            autopilot=autopilot,
            speedup=speedup,
            home=world.home,
            base_port=free_udp_port_block(2),
            max_speed_h=world.speed_m_s,
            accel_m_s2=world.accel_m_s2,
            position_noise_m=world.position_noise_m,
            params=mock_params(autopilot, speedup),
            signing_key=signing_key(config),
        )
    except ParamRangeError as exc:
        if exc.role not in MOCK_PARAM_FIELDS:
            raise
        key, value = MOCK_PARAM_FIELDS[exc.role], exc.native * exc.spec.scale
        where = f"{config.source}: " if config.source else ""
        raise ConfigError(
            f"{where}{key} {value:g} is outside what the bundled {autopilot} mock vehicles take: "
            f"{str(exc).rstrip('.')}"
        ) from None
    with fleet:
        yield list(fleet.client_urls)
