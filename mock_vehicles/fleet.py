"""A fleet of mock vehicles run by one background thread in fixed-step simulated time."""

from __future__ import annotations

import math
import random
import selectors
import socket
import threading
import time
from collections.abc import Callable, Sequence
from types import TracebackType

from mock_vehicles.dynamics import Home
from mock_vehicles.faults import Faults
from mock_vehicles.links import Endpoint, EndpointSpec, open_endpoint
from mock_vehicles.personality import personality
from mock_vehicles.signing import MockSigning
from mock_vehicles.vehicle import MockVehicle, VehicleConfig

DEFAULT_BASE_PORTS = {"udpout": 14540, "udpin": 14550, "tcp": 5760}
PORT_STRIDE = {"udpout": 1, "udpin": 1, "tcp": 10}
MAX_SELECT_WAIT_S = 0.05  # keeps stop() prompt


def endpoint_specs(link: str, host: str, base_port: int | None, count: int) -> list[EndpointSpec]:
    """Per-vehicle endpoints, PX4/ArduPilot-SITL style: base + i (UDP) or base + 10 i (TCP)."""
    if link not in DEFAULT_BASE_PORTS:
        raise ValueError(f"Unknown link {link!r}: choose udpout, udpin or tcp.")
    base = DEFAULT_BASE_PORTS[link] if base_port is None else base_port
    return [EndpointSpec(link, host, base + PORT_STRIDE[link] * i) for i in range(count)]


EPHEMERAL_START = 32768
"""The lowest port Linux hands out to unbound sockets by default (ip_local_port_range)."""


def free_port_block(n: int, *, tcp: bool = False, stride: int = 1, host: str = "127.0.0.1") -> int:
    """A base port such that base + stride*i (i < n) are all free on `host` right now, below
    the ephemeral range (Linux's starts at 32768) so no client's own socket takes it later."""
    kind = socket.SOCK_STREAM if tcp else socket.SOCK_DGRAM
    rng = random.Random()
    for _ in range(200):
        base = rng.randrange(20000, EPHEMERAL_START - stride * n)
        socks: list[socket.socket] = []
        try:
            for i in range(n):
                s = socket.socket(socket.AF_INET, kind)
                socks.append(s)
                s.bind((host, base + stride * i))
            return base
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise RuntimeError(f"No block of {n} free ports found on {host}.")


def free_udp_port_block(n: int, host: str = "127.0.0.1") -> int:
    """A base port with `n` consecutive free UDP ports on `host`."""
    return free_port_block(n, host=host)


def _armed_reader(vehicle: MockVehicle) -> Callable[[], bool]:
    """Whether `vehicle` is armed, read when called (signing refuses key changes armed)."""
    return lambda: vehicle.armed


class SeparationWatch:
    """The closest 3-D approach of any two vehicles of a fleet while either was in the air,
    in the frame of the first vehicle's home (each home offset once, flat earth)."""

    def __init__(self, vehicles: Sequence[MockVehicle]) -> None:
        self.vehicles = list(vehicles)
        first = self.vehicles[0].home
        self._offsets = [first.to_local(v.home.lat, v.home.lon, v.home.alt) for v in vehicles]
        self.closest_m = math.inf
        """The smallest distance seen, metres."""
        self.at_s: float | None = None
        """Simulated time of that look."""
        self.pair: tuple[int, int] | None = None
        """The two vehicles' sysids."""

    def _points(self) -> list[tuple[float, ...]]:
        """Every vehicle's position in the first one's home frame."""
        return [
            tuple(p + o for p, o in zip(v.position_ned, off, strict=True))
            for v, off in zip(self.vehicles, self._offsets, strict=True)
        ]

    def look(self, sim_s: float) -> None:
        """One look at every pair of vehicles of which at least one is in the air."""
        points = self._points()
        for i, a in enumerate(self.vehicles):
            for j in range(i + 1, len(self.vehicles)):
                b = self.vehicles[j]
                if a.landed and b.landed:
                    continue
                d = math.dist(points[i], points[j])
                if d < self.closest_m:
                    self.closest_m, self.at_s, self.pair = d, sim_s, (a.sysid, b.sysid)

    def final_apart_m(self) -> float:
        """How far apart (horizontally) the first two vehicles stand now."""
        a, b = self._points()[:2]
        return math.hypot(a[0] - b[0], a[1] - b[1])


class Fleet:
    """Mock vehicles with sysids 1..count, their links, and the one thread that runs them."""

    def __init__(
        self,
        count: int = 2,
        autopilot: str = "px4",
        speedup: float = 1.0,
        home: tuple[float, float, float] | None = None,
        link: str = "udpout",
        host: str = "127.0.0.1",
        base_port: int | None = None,
        spacing_m: float = 5.0,
        faults: Faults | Sequence[Faults] | None = None,
        max_speed_h: float | None = None,
        max_speed_v: float | None = None,
        takeoff_alt: float | None = None,
        params: dict[str, float] | None = None,
        endpoints: Sequence[str] | None = None,
        physics_hz: float = 50.0,
        seed: int | None = None,
        accel_m_s2: float | None = None,
        position_noise_m: float = 0.0,
        signing_key: bytes | None = None,
    ) -> None:
        """Configure the fleet; nothing is bound or started until `start()`.

        Vehicle i's home is `spacing_m` * i east of `home` (default: the autopilot's SITL
        home), and its LOCAL_NED origin is its own home. `endpoints` ("udpout:HOST:PORT", one
        per vehicle) overrides `link`, `host` and `base_port`. `accel_m_s2` limits the
        acceleration (None: first order); `position_noise_m` is the hover wander amplitude.
        `signing_key` (32 bytes) keys every vehicle (see `mock_vehicles.signing`).
        """
        if count < 1 or count > 250:
            raise ValueError("count must be between 1 and 250 vehicles.")
        if not speedup > 0:
            raise ValueError("speedup must be a positive number.")
        if not physics_hz > 0:
            raise ValueError("physics_hz must be a positive number.")
        if accel_m_s2 is not None and not 0 < accel_m_s2 < math.inf:
            raise ValueError("accel_m_s2 must be a positive number of m/s^2 (or None).")
        if not 0 <= position_noise_m < math.inf:
            raise ValueError("position_noise_m must be a non-negative number of metres.")
        if home is not None and not (
            len(home) == 3 and -89 <= home[0] <= 89 and -180 <= home[1] <= 180
        ):
            raise ValueError(
                "home must be LAT,LON,ALT with the latitude within -89 .. 89 (at a pole east "
                "has no direction) and the longitude within -180 .. 180."
            )
        kind = personality(autopilot)
        if endpoints is not None:
            specs = [EndpointSpec.parse(text) for text in endpoints]
            if len(specs) != count:
                raise ValueError(f"Need one endpoint per vehicle: got {len(specs)} for {count}.")
        else:
            specs = endpoint_specs(link, host, base_port, count)
        if isinstance(faults, Faults) or faults is None:
            per_vehicle = [faults] * count
        else:
            per_vehicle = list(faults)
            if len(per_vehicle) != count:
                raise ValueError(
                    f"Need one Faults per vehicle: got {len(per_vehicle)} for {count}."
                )
        origin = Home(*home) if home is not None else kind.default_home
        self.speedup = float(speedup)
        self.dt = 1.0 / physics_hz
        self.specs = specs
        self.vehicles = [
            MockVehicle(
                VehicleConfig(
                    sysid=i + 1,
                    personality=kind,
                    home=origin.offset(0.0, spacing_m * i),
                    max_speed_h=max_speed_h,
                    max_speed_v=max_speed_v,
                    takeoff_alt=takeoff_alt,
                    params=dict(params or {}),
                    seed=None if seed is None else seed + i,
                    accel_m_s2=accel_m_s2,
                    position_noise_m=position_noise_m,
                ),
                per_vehicle[i],
            )
            for i in range(count)
        ]
        self.signing = [
            MockSigning(v.mav, v.sysid, signing_key, _armed_reader(v)) for v in self.vehicles
        ]
        """Each vehicle's signing state; its key lasts the fleet's lifetime."""
        self._endpoints: list[Endpoint] = []
        self._selector: selectors.BaseSelector | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._steps = 0
        self._error: BaseException | None = None
        self._separation: SeparationWatch | None = None

    def watch_separation(self) -> SeparationWatch:
        """Measure, every physics step from now on, how close any two vehicles come while
        either is in the air (the truth a ground station's own figure is checked against)."""
        if self._separation is None:
            self._separation = SeparationWatch(self.vehicles)
        return self._separation

    @property
    def client_urls(self) -> list[str]:
        """pymavlink URLs a ground station connects to, one per vehicle."""
        return [spec.client_url for spec in self.specs]

    @property
    def mavsdk_urls(self) -> list[str]:
        """MAVSDK URLs a ground station connects to, one per vehicle."""
        return [spec.mavsdk_url for spec in self.specs]

    @property
    def sim_time(self) -> float:
        """Simulated seconds since `start()`."""
        return self._steps * self.dt

    @property
    def running(self) -> bool:
        """Whether the fleet thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> Fleet:
        """Bind every endpoint and start the fleet thread; a taken port raises OSError here."""
        if self._thread is not None:
            return self
        selector = selectors.DefaultSelector()
        try:
            for vehicle, spec, signing in zip(self.vehicles, self.specs, self.signing, strict=True):
                endpoint = open_endpoint(spec, vehicle.sysid, vehicle.receive, signing)
                self._endpoints.append(endpoint)
                endpoint.register(selector)
                vehicle.attach(endpoint.send)
        except OSError:
            self._close(selector)
            raise
        self._selector = selector
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="mock-fleet", daemon=True)
        self._thread.start()
        return self

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the fleet thread ends (on `stop()` or a failure); True if it has."""
        thread = self._thread
        if thread is not None:
            thread.join(timeout)
        return not self.running

    def stop(self) -> None:
        """Stop the thread and close every socket; safe to call twice or before start."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._selector is not None:
            self._close(self._selector)
            self._selector = None
        if self._error is not None:
            error, self._error = self._error, None
            raise RuntimeError("The mock fleet thread failed.") from error

    def _close(self, selector: selectors.BaseSelector) -> None:
        for endpoint in self._endpoints:
            endpoint.close()
        self._endpoints.clear()
        selector.close()

    def __enter__(self) -> Fleet:
        """Start on entering a `with` block."""
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Stop on leaving a `with` block."""
        self.stop()

    def _run(self) -> None:
        selector = self._selector
        assert selector is not None
        period = self.dt / self.speedup
        start = time.monotonic()
        try:
            while not self._stop.is_set():
                due = start + (self._steps + 1) * period
                wait = due - time.monotonic()
                # Input is read before every step, so a late fleet never lets simulated time
                # run ahead of datagrams that arrived on time.
                for key, _ in selector.select(min(max(wait, 0.0), MAX_SELECT_WAIT_S)):
                    key.data(key.fileobj, selector)
                now = time.monotonic()
                if now >= due:
                    self._steps += 1
                    sim = self._steps * self.dt
                    for vehicle in self.vehicles:
                        vehicle.step(sim, self.dt, now)
                    if self._separation is not None:
                        self._separation.look(sim)
        except BaseException as exc:  # surfaced by stop(), never lost in a daemon thread
            self._error = exc
