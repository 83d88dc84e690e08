"""The pilot's instruments: depth, heading, altimeter and DVL readings made from the true state
with noise, bias, dropouts, a drift, ranges and the instructor's failures.

Usage (the live loop, :class:`kaxan.runner.live.app.Simulator`)::

    suite = SensorSuite(scenario.sensors, step=0.016, output_names=plant.output_names,
                        seabed_depth=scenario.seabed_depth)
    suite.update(t, out, depth_bias, heading_bias)   # after each step: the readings at t
    suite.row()                                      # telemetry (formats.sensors.COLUMNS)
    suite.message(t)                                 # the stream's sensor datagram (hud = true), or None
    suite.held("z")                                  # what a controller reads instead of z
    suite.inject("dvl", "fail")                      # the instructor's `sensor dvl fail`

Models (SI units; the truth is the FMU's outputs; ``n`` standard normal, one per sample):

* depth (pressure): z + b_instructor + bias + sigma n (the instructor's ``bias depth``, the FMU
  input the built-in PID sees, is the same transducer's, so it is in the reading too);
* heading (compass / gyro): psi + b_instructor + bias + drift (t - t0) + sigma n, not wrapped
  (like psi: a controller's derivative sees no jump at north);
* altimeter (down-looking echo sounder): altitude / (cos phi cos theta) + bias + sigma n, a
  reading only between ``min_range`` and ``range`` ("out of range" beyond);
* DVL: the body-frame velocity over ground (u, v, w) + bias + sigma n, with bottom lock only while
  the altitude is between ``min_range`` and ``range``.

Each sample is lost with the probability ``dropout``; ``rate`` > 0 holds a sample for 1/rate s.
The noise is drawn in blocks (numpy, seeded by the scenario's seed and the block's number) and
indexed by the step number k = t/h, so a step costs a few float operations and a rewound run
reads the same noise again. The instructor's commands (``sensor NAME fail|stuck|ok|bias V|noise
V|dropout P|drift DEG_PER_MIN|range M``) act on top of the scenario's figures until ``ok``.
"""
from __future__ import annotations

import math

import numpy as np

from ..formats.sensors import COLUMNS, FLAG_HUD, SENSORS, VALID_BITS, SensorConfig, SensorMessage

_BLOCK_BITS = 12
BLOCK = 1 << _BLOCK_BITS         # steps of noise drawn at a time
_CHUNK_BITS = 8                  # ... handed to the step as Python floats this many at a time
_CHUNK = 1 << _CHUNK_BITS        # (a 10 s run used to convert 41 s of it: 2 ms, 2 us a step)
MESSAGE_PERIOD = 0.1             # s of simulated time between two sensor datagrams
_NAN = math.nan
#: the true state each sensor stands in for, as a controller reads it (README "Controllers")
CONTROLLER_SOURCES = {"z": ("depth", 0), "psi": ("heading", 1), "altitude": ("altimeter", 2),
                      "u": ("dvl", 3), "v": ("dvl", 4), "w": ("dvl", 5)}
_TRUTH = ("z", "psi", "altitude", "u", "v", "w", "phi", "theta")
FELT_CURRENT = ("current_north", "current_east", "current_down")
MODES = ("fail", "stuck", "ok", "bias", "noise", "dropout", "drift", "range")


class SensorSuite:
    def __init__(self, config: SensorConfig | None, step: float, output_names, seabed_depth: float | None = None):
        self.config = (config or SensorConfig()).copy()
        self.base = self.config.copy()                  # the scenario's figures (``ok`` restores them)
        self.h = float(step)
        if seabed_depth is None:                        # the shipped FMU's seabed (formats.scenario.site_defaults)
            from ..formats.scenario import site_defaults
            seabed_depth = site_defaults()["seabed_depth"]
        self.seabed_depth = float(seabed_depth)
        names = list(output_names)
        self._has_altitude = "altitude" in names
        self._index = [names.index(n) if n in names else -1 for n in _TRUTH]
        self._block = self._chunk = -1
        self._block_normal = self._block_uniform = None     # the block's draws (numpy)
        self._normal: list = []                             # ... this chunk's rows of them
        self._uniform: list = []
        self.values = [_NAN] * 6                        # depth, heading, altitude, u, v, w (NaN: none)
        self.held_values = [0.0] * 6                    # the last good reading of each
        self.valid = 0
        self.failed = {name: False for name in SENSORS}
        self.stuck = {name: None for name in SENSORS}   # the frozen reading(s) of a stuck sensor
        self._drift_offset, self._drift_t0 = 0.0, 0.0
        self._last_sample = {name: None for name in SENSORS}
        self._kept = {name: [_NAN] * (last - first) for name, first, last in _SLOTS}
        self.track_held = False                         # True while a controller flies on the sensors
        self._read_current = None
        self._sent_at = None
        self.t = None
        import operator

        pick = operator.itemgetter(*[max(j, 0) for j in self._index])
        if self._has_altitude:
            self._pick = pick
        else:
            self._pick = lambda out: (lambda v: (v[0], v[1], None) + v[3:])(pick(out))
        self._prepare()

    @classmethod
    def for_run(cls, scenario, plant, step: float) -> "SensorSuite | None":
        """The instruments of a run of ``scenario`` on ``plant`` (its ``output_names``), or None
        when its ``[sensors]`` says ``on = false``."""
        config = getattr(scenario, "sensors", None)
        if config is not None and not config.on:
            return None
        suite = cls(config, step, plant.output_names, getattr(scenario, "seabed_depth", None))
        md = getattr(plant.session, "model_description", None)
        names = {v.name for v in md.modelVariables} if md is not None else set()
        if all(n in names for n in FELT_CURRENT):
            suite._read_current = plant.session.reader(FELT_CURRENT)
        return suite

    def felt_current(self) -> tuple[float, float, float] | None:
        """(speed, alpha, beta) of the current at the vehicle now -- uniform, profile and variation,
        the FMU's ``current_north/east/down`` (what a DVL's water track against its bottom track
        tells a pilot) -- or None when the FMU has no such outputs.  Read when asked, not per step."""
        if self._read_current is None:
            return None
        n, e, d = self._read_current()
        speed = math.sqrt(n * n + e * e + d * d)
        return speed, math.atan2(d, n), math.atan2(e, math.sqrt(n * n + d * d))

    # -- what the run shows -------------------------------------------------------------------
    @property
    def columns(self) -> tuple[str, ...]:
        return COLUMNS

    @property
    def hud(self) -> bool:
        return self.config.hud

    def row(self) -> list:
        """The telemetry values (formats.sensors.COLUMNS): readings (NaN when none) and the valid
        bits, as numbers (the telemetry writer formats them in its thread: shortest round-trip
        digits, what a resumed run must write again bit for bit)."""
        return self.values + [self.valid]

    def message(self, t: float) -> SensorMessage | None:
        """The stream's sensor datagram for the state at t, or None: it goes only to a HUD that
        shows the readings (``[sensors] hud = true``), at most every :data:`MESSAGE_PERIOD` s of
        simulated time (the HUD redraws its numbers at 20 Hz; the viewer keeps the last one)."""
        if not self.config.hud or (self._sent_at is not None and 0.0 <= t - self._sent_at < MESSAGE_PERIOD - 1e-9):
            return None
        self._sent_at = t
        failed = sum(VALID_BITS[n] for n in SENSORS if self.failed[n] or self.stuck[n] is not None)
        v = self.values
        return SensorMessage(t=t, depth=v[0], heading=v[1], altitude=v[2], dvl=(v[3], v[4], v[5]),
                             valid=self.valid, failed=failed, flags=FLAG_HUD if self.config.hud else 0)

    def held(self, source: str) -> float:
        """The last good reading standing in for the vehicle output ``source`` (z, psi, altitude,
        u, v, w): what a controller flying on the sensors reads."""
        return self.held_values[CONTROLLER_SOURCES[source][1]]

    # -- the noise ----------------------------------------------------------------------------
    def _load(self, chunk: int) -> None:
        """The noise of steps chunk * _CHUNK ... as lists; its block drawn first if it is new
        (the draws are the block's whatever the chunk: one seeded generator per block)."""
        block = chunk >> (_BLOCK_BITS - _CHUNK_BITS)
        if block != self._block:
            rng = np.random.default_rng([self.config.seed, block])
            self._block_normal = rng.standard_normal((BLOCK, 6))
            self._block_uniform = rng.random((BLOCK, 4))
            self._block = block
        first = (chunk << _CHUNK_BITS) & (BLOCK - 1)
        self._normal = self._block_normal[first:first + _CHUNK].tolist()
        self._uniform = self._block_uniform[first:first + _CHUNK].tolist()
        self._chunk = chunk

    # -- one step -----------------------------------------------------------------------------
    def _prepare(self) -> None:
        """The figures the step needs, as locals (again after every inject)."""
        sp = self.config.specs
        d, h, a, v = sp["depth"], sp["heading"], sp["altimeter"], sp["dvl"]
        self._c = (d.bias, d.noise, h.bias, h.noise, a.bias, a.noise, a.min_range, a.range,
                   v.bias, v.noise, v.min_range, v.range)
        self._rates = any(x.rate for x in sp.values())
        # the fast path: nothing lost, failed, frozen or sampled slower than the loop
        self._simple = not (self._rates or any(x.dropout for x in sp.values())
                            or any(self.failed.values()) or any(x is not None for x in self.stuck.values()))

    def update(self, t: float, out, depth_bias: float = 0.0, heading_bias: float = 0.0) -> None:
        """The readings at time t from the outputs ``out`` (in ``output_names`` order)."""
        self.t = t
        k = int(t / self.h + 0.5)
        chunk, i = k >> _CHUNK_BITS, k & (_CHUNK - 1)
        if chunk != self._chunk:
            self._load(chunk)
        n = self._normal[i]
        z, psi, alt, uu, vv, ww, phi, theta = self._pick(out)
        if alt is None:
            alt = self.seabed_depth - z - 0.25
        bd, sd, bh, sh, ba, sa, amin, amax, bv, sv, vmin, vmax = self._c
        spec_h = self.config.specs["heading"]
        heading = psi + heading_bias + bh + sh * n[1]
        if spec_h.drift or self._drift_offset:
            heading += self._drift_offset + spec_h.drift * (t - self._drift_t0)
        tilt = math.cos(phi) * math.cos(theta)
        r = alt / (tilt if tilt > 0.2 else 0.2)
        valid = 3
        if amin <= r <= amax:
            r += ba + sa * n[2]
            valid = 7
        else:
            r = _NAN
        if vmin <= alt <= vmax:
            values = [z + depth_bias + bd + sd * n[0], heading, r,
                      uu + bv + sv * n[3], vv + bv + sv * n[4], ww + bv + sv * n[5]]
            valid |= 8
        else:
            values = [z + depth_bias + bd + sd * n[0], heading, r, _NAN, _NAN, _NAN]
        if not self._simple:
            valid = self._degrade(t, values)            # (keeps the last good readings itself)
        self.values, self.valid = values, valid
        if self.track_held and self._simple:
            held = self.held_values
            for name, first, last in _SLOTS:
                if valid & VALID_BITS[name]:
                    held[first:last] = values[first:last]

    def _degrade(self, t: float, values: list) -> int:
        """Sample rates, dropouts, failures and frozen sensors on this step's readings."""
        specs, valid = self.config.specs, 0
        u = self._uniform[int(t / self.h + 0.5) & (_CHUNK - 1)]      # (update loaded its chunk)
        for j, (name, first, last) in enumerate(_SLOTS):
            s = specs[name]
            if s.rate and not self._sampled(name, t, s):
                values[first:last] = self._kept[name]          # hold the last sample
            elif s.dropout and u[j] < s.dropout:
                values[first:last] = [_NAN] * (last - first)
            self._kept[name] = values[first:last]
            if self.failed[name]:
                values[first:last] = [_NAN] * (last - first)
            elif self.stuck[name] is not None:
                values[first:last] = self.stuck[name]
            if values[first] == values[first]:              # not NaN
                valid |= VALID_BITS[name]
                self.held_values[first:last] = values[first:last]
        return valid

    def _sampled(self, name: str, t: float, spec) -> bool:
        """True when ``name`` takes a new sample at t (every step, or at its rate)."""
        if not spec.rate:
            return True
        sample = math.floor(t * spec.rate + 1e-9)
        if sample == self._last_sample[name]:
            return False
        self._last_sample[name] = sample
        return True

    # -- the instructor -----------------------------------------------------------------------
    def inject(self, sensor: str, mode: str, value: float | None = None) -> None:
        """``sensor NAME MODE [VALUE]`` (formats.instructor): fail, stuck, ok (back to the scenario's
        figures), or a new bias, noise, dropout, drift (heading, rad/s) or range (altimeter, DVL)."""
        spec = self.config.specs[sensor]
        t = self.t if self.t is not None else 0.0
        if mode == "fail":
            self.failed[sensor] = True
        elif mode == "stuck":
            first, last = _RANGES[sensor]
            held = self.values[first:last]
            if held[0] != held[0] and (self.track_held or not self._simple):
                held = self.held_values[first:last]     # a lost sample: the last good reading
            self.stuck[sensor] = held                   # (out of range: "no echo" stays)
        elif mode == "ok":
            self.failed[sensor], self.stuck[sensor] = False, None
            if sensor == "heading":              # healthy again: re-aligned, the drift so far gone
                self._drift_offset, self._drift_t0 = 0.0, t
            base = self.base.specs[sensor]
            for attr in ("noise", "bias", "dropout", "drift", "min_range", "range", "rate"):
                setattr(spec, attr, getattr(base, attr))
        elif mode == "drift":
            self._fold_drift(t)
            spec.drift = float(value)
        elif mode == "range":
            spec.range = float(value)
        else:                                          # bias, noise, dropout
            setattr(spec, mode, float(value))
        self._prepare()

    def _fold_drift(self, t: float) -> None:
        """Keep the heading's drift so far when its rate changes."""
        spec = self.config.specs["heading"]
        self._drift_offset += spec.drift * (t - self._drift_t0)
        self._drift_t0 = t

    # -- checkpoints on disk (kaxan.runner.live.recovery) -----------------------------------------
    #: a spec's figures the instructor can change (``ok`` puts the scenario's back)
    SPEC_FIELDS = ("noise", "bias", "dropout", "rate", "drift", "min_range", "range")

    def checkpoint(self) -> dict:
        """What a resumed run needs to read on as this one would (JSON: NaN as null, an infinite
        range as "inf"): the instructor's changes, failures and frozen readings, the gyro's drift
        so far, the held samples of slow sensors and the last good readings.  The noise itself is
        not stored: it is a function of the seed and the step number."""
        return {"specs": {n: {a: _encode(getattr(self.config.specs[n], a)) for a in self.SPEC_FIELDS}
                          for n in SENSORS},
                "failed": {n: self.failed[n] for n in SENSORS},
                "stuck": {n: None if self.stuck[n] is None else _encode_list(self.stuck[n]) for n in SENSORS},
                "drift": [self._drift_offset, self._drift_t0],
                "last_sample": {n: self._last_sample[n] for n in SENSORS},
                "kept": {n: _encode_list(self._kept[n]) for n in SENSORS},
                "held": _encode_list(self.held_values), "values": _encode_list(self.values),
                "valid": self.valid, "sent_at": self._sent_at, "t": self.t}

    def load_checkpoint(self, doc: dict) -> None:
        """Back to :meth:`checkpoint`'s state (``doc`` checked by :meth:`check_checkpoint`)."""
        for n in SENSORS:
            for a in self.SPEC_FIELDS:
                setattr(self.config.specs[n], a, _decode(doc["specs"][n][a]))
            self.failed[n] = doc["failed"][n]
            self.stuck[n] = None if doc["stuck"][n] is None else _decode_list(doc["stuck"][n])
            self._last_sample[n] = doc["last_sample"][n]
            self._kept[n] = _decode_list(doc["kept"][n])
        self._drift_offset, self._drift_t0 = (float(x) for x in doc["drift"])
        self.held_values = _decode_list(doc["held"])
        self.values, self.valid = _decode_list(doc["values"]), doc["valid"]
        self._sent_at, self.t = doc["sent_at"], doc["t"]
        self._prepare()

    @staticmethod
    def check_checkpoint(doc, where: str, error) -> dict:
        """``doc`` if it is a :meth:`checkpoint`; else ``error`` naming the field."""
        def number(v, nan=False, inf=False):
            if v is None:
                return nan
            if v in ("inf", "-inf"):
                return inf
            return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)

        def numbers(v, n, nan=True):
            return isinstance(v, list) and len(v) == n and all(number(x, nan=nan) for x in v)

        def per_sensor(key, ok, what):
            table = doc.get(key)
            if not isinstance(table, dict):
                raise error(f"{where}{key}: missing or not an object")
            for n in SENSORS:
                if n not in table or not ok(n, table[n]):
                    raise error(f"{where}{key}.{n}: missing or not {what} ({table.get(n)!r})")

        if not isinstance(doc, dict):
            raise error(f"{where.rstrip('.')}: not an object ({doc!r})"[:200])
        sizes = {n: last - first for n, (first, last) in _RANGES.items()}
        per_sensor("specs", lambda n, v: isinstance(v, dict) and all(
            a in v and number(v[a], inf=a == "range") for a in SensorSuite.SPEC_FIELDS),
            "its figures (" + ", ".join(SensorSuite.SPEC_FIELDS) + ")")
        per_sensor("failed", lambda n, v: isinstance(v, bool), "true or false")
        per_sensor("stuck", lambda n, v: v is None or numbers(v, sizes[n]), "null or its readings")
        per_sensor("last_sample", lambda n, v: v is None or (isinstance(v, int) and not isinstance(v, bool)),
                   "null or an integer")
        per_sensor("kept", lambda n, v: numbers(v, sizes[n]), "its readings")
        if not numbers(doc.get("drift"), 2, nan=False):
            raise error(f"{where}drift: not [offset, t0] ({doc.get('drift')!r})")
        for key in ("held", "values"):
            if not numbers(doc.get(key), 6, nan=key == "values"):
                raise error(f"{where}{key}: not 6 readings ({doc.get(key)!r})"[:200])
        v = doc.get("valid")
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 15:
            raise error(f"{where}valid: not bits 0..15 ({v!r})")
        for key in ("sent_at", "t"):
            if not number(doc.get(key), nan=True):
                raise error(f"{where}{key}: not a number or null ({doc.get(key)!r})")
        return doc

    def state(self, sensor: str) -> str:
        """What the instructor's console shows of a sensor: ok, FAILED, STUCK, and the overrides."""
        if self.failed[sensor]:
            return "FAILED"
        if self.stuck[sensor] is not None:
            return "STUCK"
        base, spec = self.base.specs[sensor], self.config.specs[sensor]
        changed = [a for a in ("bias", "noise", "dropout", "drift", "range") if getattr(spec, a) != getattr(base, a)]
        return "ok" + (f" ({', '.join(changed)} changed)" if changed else "")


_EVERY = (True, True, True, True)
_RANGES = {"depth": (0, 1), "heading": (1, 2), "altimeter": (2, 3), "dvl": (3, 6)}
_SLOTS = [(name, *_RANGES[name]) for name in SENSORS]


def _encode(v: float):
    """A float for JSON: NaN as null, an infinity as "inf"/"-inf"."""
    if v != v:
        return None
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _decode(v) -> float:
    if v is None:
        return _NAN
    return float(v)                       # float("inf") reads "inf"


def _encode_list(values) -> list:
    return [_encode(v) for v in values]


def _decode_list(values) -> list:
    return [_decode(v) for v in values]
