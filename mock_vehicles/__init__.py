"""Mock MAVLink multirotors (PX4 or ArduPilot personality) over UDP/TCP for tests and demos."""

from mock_vehicles.dynamics import Home, SpeedLimits
from mock_vehicles.faults import Faults
from mock_vehicles.fleet import Fleet, endpoint_specs, free_port_block, free_udp_port_block
from mock_vehicles.links import EndpointSpec
from mock_vehicles.param_tables import ParamSpec
from mock_vehicles.params import ParamRangeError
from mock_vehicles.personality import (
    ARDUPILOT,
    PX4,
    Behaviour,
    Mode,
    Personality,
    personality,
)
from mock_vehicles.vehicle import MockVehicle, VehicleConfig

__all__ = [
    "ARDUPILOT",
    "PX4",
    "Behaviour",
    "EndpointSpec",
    "Faults",
    "Fleet",
    "Home",
    "MockVehicle",
    "Mode",
    "ParamRangeError",
    "ParamSpec",
    "Personality",
    "SpeedLimits",
    "VehicleConfig",
    "endpoint_specs",
    "free_port_block",
    "free_udp_port_block",
    "personality",
]
