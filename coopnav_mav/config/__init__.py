"""Mission configs: the TOML schema, its validation, and the resolved ``MissionConfig``.

The dataclasses below are the schema: each TOML table is one of them, and a field's
default and type (read with ``typing.get_type_hints``) are the key's default and type, so
neither is written anywhere else. Reading a table checks types; :func:`validate` then
checks ranges, choices and how fields fit together, and :func:`check_feasible` runs the
one search (is the target reachable?), once per map, start and target.

Every error a user can cause is a ``ConfigError`` whose message is one sentence naming
the file and the field. Unknown keys are errors, so a typo never silently falls back to
a default. Every number must be finite and lie in the physical range ``RANGES`` gives for
its field, and a map is at most ``MAX_MAP_SIDE`` cells a side, checked before it is built.

The package's modules, each one job: ``schema`` (the dataclasses and the choices they
take), ``ranges`` (``Range``, the numeric limits and ``ConfigError``), ``reading`` (TOML to
a config: ``load_config``, ``parse_config``) and ``checks`` (``validate``,
``check_feasible``, ``validated``, ``check_ceiling``, the ``RANGES`` of every field). The
package exposes what a user of configs needs: the schema's dataclasses, ``ConfigError``,
and reading and checking a config; the rest is imported from its module.
"""

from coopnav_mav.config.checks import check_ceiling, validated
from coopnav_mav.config.ranges import ConfigError
from coopnav_mav.config.reading import load_config, parse_config
from coopnav_mav.config.schema import (
    GeoReference,
    GroundStationConfig,
    MissionConfig,
    VehicleRoleConfig,
    VehiclesConfig,
    WorldConfig,
)

__all__ = [
    "ConfigError",
    "GeoReference",
    "GroundStationConfig",
    "MissionConfig",
    "VehicleRoleConfig",
    "VehiclesConfig",
    "WorldConfig",
    "check_ceiling",
    "load_config",
    "parse_config",
    "validated",
]
