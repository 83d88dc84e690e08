"""The pilot's instruments as files and wire see them: a scenario's ``[sensors]`` section, the
telemetry columns, the stream's sensor datagram.

The model of the sensors (noise, bias, dropout, failures, ranges) is
:mod:`kaxan.runner.training.sensors`; this module only describes them.

Scenario section (every key optional; the defaults are the figures of small ROV instruments)::

    [sensors]
    on = true            # false: no sensors at all (no columns, no datagram)
    hud = false          # true: the HUD shows the sensors' readings instead of the true state
    seed = 1             # the noise: the same seed, the same readings (also after a rewind)
    [sensors.depth]      # pressure sensor
    noise = 0.01         # m, standard deviation of white noise
    bias = 0.0           # m
    dropout = 0.0        # probability that a sample is lost, 0..1
    rate = 0.0           # Hz of new samples (held between them); 0: every step
    [sensors.heading]    # compass / gyro
    noise_deg = 0.5      # (noise, bias in rad without the _deg suffix)
    bias_deg = 0.0
    drift_deg_per_min = 0.0   # a gyro's drift
    [sensors.altimeter]  # range to the seabed below
    noise = 0.02
    min_range = 0.3      # m: closer is no reading
    range = 30.0         # m: farther is "out of range"
    [sensors.dvl]        # Doppler velocity log: velocity over ground, body frame
    noise = 0.01         # m/s
    min_range = 0.3      # m of altitude for bottom lock
    range = 50.0         # m of altitude: above it the bottom lock is lost

Telemetry columns (:data:`COLUMNS`, after the vehicle's and a tether's): ``sensor.depth`` [m],
``sensor.heading`` [rad, not wrapped, like ``psi``], ``sensor.altitude`` [m], ``sensor.dvl_u``,
``sensor.dvl_v``, ``sensor.dvl_w`` [m/s, body frame, over ground], each NaN while it gives no
reading, and ``sensor.valid``: the bits of
:data:`VALID_BITS` of the readings there are.

Sensor datagram, version 1 (little-endian, :data:`SENSOR_SIZE` = 76 bytes), sent just *before*
the state message it belongs to, with its seq, like the tether's (:mod:`.stream`)::

    offset  type       field
    0       4 bytes    magic  b"KXSE"
    4       uint16     version (1)
    6       uint16     flags: bit0 the HUD shows these readings instead of the true state
    8       uint32     seq of the state message it goes with
    12      float64    t: simulation time [s]
    20      6*float64  depth [m], heading [rad], altitude [m], dvl u, v, w [m/s] (0 where not valid)
    68      uint32     valid: VALID_BITS of the readings there are
    72      uint32     failed: VALID_BITS of the sensors the instructor failed or froze
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field, replace

SENSORS = ("depth", "heading", "altimeter", "dvl")
VALID_BITS = {"depth": 1, "heading": 2, "altimeter": 4, "dvl": 8}
COLUMNS = ("sensor.depth", "sensor.heading", "sensor.altitude", "sensor.dvl_u", "sensor.dvl_v",
           "sensor.dvl_w", "sensor.valid")
#: the readings' units, for texts
UNITS = {"depth": "m", "heading": "deg", "altimeter": "m", "dvl": "m/s"}

SENSOR_MAGIC = b"KXSE"
SENSOR_VERSION = 1
FLAG_HUD = 1 << 0
_SENSOR_FORMAT = struct.Struct("<4sHHI7dII")
SENSOR_SIZE = _SENSOR_FORMAT.size

MAX_RANGE = 1000.0      # m: an altimeter's or a DVL's range in a scenario
RATE_MAX = 1000.0       # Hz


@dataclass
class SensorSpec:
    """One instrument: white noise (standard deviation), a constant bias, the chance a sample is
    lost, its sample rate, and for the heading a drift, for the altimeter and the DVL the range of
    altitudes in which they give a reading. SI units, angles in rad (drift rad/s)."""

    noise: float = 0.0
    bias: float = 0.0
    dropout: float = 0.0
    rate: float = 0.0            # Hz; 0: a new sample every step
    drift: float = 0.0           # rad/s (heading)
    min_range: float = 0.0       # m (altimeter, DVL)
    range: float = math.inf      # m (altimeter, DVL)


def default_specs() -> dict[str, SensorSpec]:
    """Figures of small-ROV instruments: a pressure sensor good to a centimetre, a fluxgate
    compass to half a degree, a 500 kHz altimeter (0.3 .. 30 m), a DVL locked from 0.3 to 50 m
    of altitude (velocity noise 1 cm/s)."""
    return {"depth": SensorSpec(noise=0.01),
            "heading": SensorSpec(noise=math.radians(0.5)),
            "altimeter": SensorSpec(noise=0.02, min_range=0.3, range=30.0),
            "dvl": SensorSpec(noise=0.01, min_range=0.3, range=50.0)}


@dataclass
class SensorConfig:
    """A scenario's ``[sensors]`` (module docstring)."""

    on: bool = True
    hud: bool = False
    seed: int = 1
    specs: dict = field(default_factory=default_specs)

    def copy(self) -> "SensorConfig":
        return SensorConfig(self.on, self.hud, self.seed, {k: replace(v) for k, v in self.specs.items()})


#: [sensors.NAME] keys: key -> (SensorSpec field, is an angle, (low, high, unit))
_KEYS = {
    "depth": {"noise": ("noise", False, (0.0, 10.0, "m")), "bias": ("bias", False, (-100.0, 100.0, "m")),
              "dropout": ("dropout", False, (0.0, 1.0, "")), "rate": ("rate", False, (0.0, RATE_MAX, "Hz"))},
    "heading": {"noise": ("noise", True, (0.0, math.pi, "rad")), "bias": ("bias", True, (-math.pi, math.pi, "rad")),
                "dropout": ("dropout", False, (0.0, 1.0, "")), "rate": ("rate", False, (0.0, RATE_MAX, "Hz"))},
    "altimeter": {"noise": ("noise", False, (0.0, 10.0, "m")), "bias": ("bias", False, (-100.0, 100.0, "m")),
                  "dropout": ("dropout", False, (0.0, 1.0, "")), "rate": ("rate", False, (0.0, RATE_MAX, "Hz")),
                  "min_range": ("min_range", False, (0.0, MAX_RANGE, "m")),
                  "range": ("range", False, (0.0, MAX_RANGE, "m"))},
    "dvl": {"noise": ("noise", False, (0.0, 10.0, "m/s")), "bias": ("bias", False, (-10.0, 10.0, "m/s")),
            "dropout": ("dropout", False, (0.0, 1.0, "")), "rate": ("rate", False, (0.0, RATE_MAX, "Hz")),
            "min_range": ("min_range", False, (0.0, MAX_RANGE, "m")),
            "range": ("range", False, (0.0, MAX_RANGE, "m"))},
}
DRIFT_MAX_DEG_PER_MIN = 60.0


def parse_sensors(table, section_cls, source: str, problems: list) -> SensorConfig:
    """``[sensors]`` of a scenario -> SensorConfig; problems appended as ``file: [sensors...] key: why``.
    ``section_cls`` is the scenario reader's typed table (:class:`kaxan.runner.formats.scenario._Section`)."""
    config = SensorConfig()
    head = section_cls(source, "sensors", table, problems)
    config.on = head.boolean("on", True)
    config.hud = head.boolean("hud", False)
    seed = head.table.get("seed", 1)
    head.used.add("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 32:
        problems.append(f"{head.where('seed')}: expected a whole number within 0 .. {2 ** 32 - 1}, got {seed!r}")
    else:
        config.seed = seed
    for name in SENSORS:
        if name not in head.table:
            continue
        head.used.add(name)
        sec = section_cls(source, f"sensors.{name}", head.table[name], problems)
        spec = config.specs[name]
        for key, (attr, angle, within) in _KEYS[name].items():
            v = sec.number(key, angle=angle, within=within)
            if v is not None:
                setattr(spec, attr, v)
        if name == "heading" and "drift_deg_per_min" in sec.table:
            v = sec.number("drift_deg_per_min", within=(-DRIFT_MAX_DEG_PER_MIN, DRIFT_MAX_DEG_PER_MIN, "deg/min"))
            if v is not None:
                spec.drift = math.radians(v) / 60.0
        if spec.range < spec.min_range:
            problems.append(f"{sec.where('range')}: {spec.range:g} m is below min_range {spec.min_range:g} m")
        sec.finish()
    head.finish()
    return config


# -- the stream's sensor datagram -------------------------------------------------------------------
class SensorFormatError(ValueError):
    """A datagram that is not a valid version-1 sensor datagram."""


@dataclass
class SensorMessage:
    """The instruments at one instant (module docstring)."""

    seq: int = 0
    t: float = 0.0
    depth: float = 0.0
    heading: float = 0.0
    altitude: float = 0.0
    dvl: tuple = (0.0, 0.0, 0.0)
    valid: int = 0
    failed: int = 0
    flags: int = 0

    def has(self, sensor: str) -> bool:
        return bool(self.valid & VALID_BITS[sensor])

    @property
    def hud(self) -> bool:
        return bool(self.flags & FLAG_HUD)


def encode_sensors(msg: SensorMessage) -> bytes:
    values = (msg.depth, msg.heading, msg.altitude, *msg.dvl)
    values = tuple(v if math.isfinite(v) else 0.0 for v in values)
    return _SENSOR_FORMAT.pack(SENSOR_MAGIC, SENSOR_VERSION, msg.flags & 0xFFFF, msg.seq & 0xFFFFFFFF,
                               msg.t, *values, msg.valid & 0xF, msg.failed & 0xF)


def decode_sensors(data: bytes) -> SensorMessage:
    """Unpack a sensor datagram; SensorFormatError naming what is wrong."""
    if len(data) != SENSOR_SIZE:
        raise SensorFormatError(f"sensor datagram has {len(data)} bytes, expected {SENSOR_SIZE}")
    magic, version, flags, seq, t, depth, heading, alt, u, v, w, valid, failed = _SENSOR_FORMAT.unpack(data)
    if magic != SENSOR_MAGIC:
        raise SensorFormatError(f"bad magic {magic!r}")
    if version != SENSOR_VERSION:
        raise SensorFormatError(f"unsupported sensor version {version}, this build reads {SENSOR_VERSION}")
    if not all(math.isfinite(x) for x in (t, depth, heading, alt, u, v, w)):
        raise SensorFormatError("non-finite value in sensor datagram")
    if valid > 0xF or failed > 0xF:
        raise SensorFormatError(f"unknown sensor bits {valid:#x}/{failed:#x}")
    return SensorMessage(seq, t, depth, heading, alt, (u, v, w), valid, failed, flags)
