"""A small, real parameter table with the MAVLink parameter protocol's value encodings."""

from __future__ import annotations

import math
import struct

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mock_vehicles.param_tables import ParamSpec


class ParamRangeError(ValueError):
    """A value a parameter does not take (unknown, not finite or outside its range), as a
    real autopilot refuses such a PARAM_SET; `role` is the SI role it was set by, if any."""

    def __init__(self, spec: ParamSpec, native: float, role: str | None = None) -> None:
        self.spec, self.native, self.role = spec, native, role
        low, high = (f"{v * spec.scale:g}" for v in (spec.low, spec.high))
        unit = "" if spec.scale == 1 else f" (x {spec.scale:g} in SI units: {low} .. {high})"
        super().__init__(
            f"{spec.name} = {native:g} is out of its range {spec.low:g} .. {spec.high:g}{unit}."
        )


class ParamTable:
    """Named values in native units, read by role in SI units, encoded as PARAM_VALUE expects."""

    def __init__(self, specs: tuple[ParamSpec, ...], bytewise: bool) -> None:
        """Table of `specs` at their defaults; `bytewise` selects PX4's integer encoding."""
        self._specs = specs
        self._index = {spec.name: i for i, spec in enumerate(specs)}
        self._by_role = {spec.role: spec for spec in specs if spec.role}
        self._values = {spec.name: float(spec.default) for spec in specs}
        self._bytewise = bytewise

    def __len__(self) -> int:
        """Number of parameters (PARAM_VALUE.param_count)."""
        return len(self._specs)

    def get(self, role: str) -> float:
        """Value of the parameter playing `role`, in SI units."""
        spec = self._by_role[role]
        return self._values[spec.name] * spec.scale

    def set_role(self, role: str, si_value: float) -> None:
        """Set the parameter playing `role` from an SI value (constructor overrides)."""
        spec = self._by_role[role]
        if not self.set_native(spec.name, si_value / spec.scale):
            raise ParamRangeError(spec, si_value / spec.scale, role)

    def has_role(self, role: str) -> bool:
        """Whether this autopilot has a parameter for `role`."""
        return role in self._by_role

    def spec(self, name: str) -> ParamSpec | None:
        """The spec of parameter `name`, or None."""
        index = self._index.get(name)
        return None if index is None else self._specs[index]

    def set_native(self, name: str, value: float) -> bool:
        """Set `name` in native units; False if unknown, not finite or out of its range (the
        one rule for what the table takes: PARAM_SET, constructor overrides and roles)."""
        spec = self.spec(name)
        if spec is None or not (math.isfinite(value) and spec.low <= value <= spec.high):
            return False
        self._values[name] = float(round(value)) if spec.is_int else float(value)
        return True

    def lookup(self, name: str, index: int) -> int | None:
        """Index of the parameter a PARAM_REQUEST_READ means (by index if >= 0, else by name)."""
        if index >= 0:
            return index if index < len(self._specs) else None
        return self._index.get(name)

    def index_of(self, name: str) -> int | None:
        """Index of `name`, or None."""
        return self._index.get(name)

    def decode_set(self, name: str, wire_value: float, wire_type: int) -> float:
        """Native value carried by a PARAM_SET (undoing PX4's bytewise integer encoding)."""
        spec = self._specs[self._index[name]] if name in self._index else None
        if spec and spec.is_int and self._bytewise and wire_type != mavlink.MAV_PARAM_TYPE_REAL32:
            return float(struct.unpack("<i", struct.pack("<f", wire_value))[0])
        return wire_value

    def value_message(self, mav: mavlink.MAVLink, index: int) -> mavlink.MAVLink_message:
        """PARAM_VALUE for parameter `index`."""
        spec = self._specs[index]
        value = self._values[spec.name]
        if spec.is_int and self._bytewise:
            value = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        return mav.param_value_encode(
            spec.name.encode(), value, spec.param_type, len(self._specs), index
        )
