"""SI base units of the unit strings FMUs declare, as SSP writes them (``<ssc:BaseUnit>``).

Usage::

    from kaxan.runner.fmi.units import base_unit, same_unit
    base_unit("N.m.s2/rad2")      # BaseUnit(kg=1, m=2, s=0, ..., rad=-2, factor=1.0, offset=0.0)
    same_unit("N.m", "J")         # True: the same quantity in the same scale

FMI 2.0 (§2.2.2) and SSP 1.0 (§5.3, ``ssc:Unit``) describe a unit by the exponents of the SI
base units kg, m, s, A, K, mol, cd and rad, a factor and an offset (value in base units =
factor * value + offset). The unit strings themselves follow the Modelica grammar (Modelica
Language Specification 3.6, §19.1): factors joined by ``.``, one ``/``, an integer exponent
after a symbol (``m/s2``, ``N.m.s2/rad2``, ``V/(m.s)``, ``1/s``), a symbol optionally with an
SI prefix (``km``, ``mA``; a whole symbol wins: ``min`` is minutes, ``mol`` moles).
:func:`base_unit` returns None for a string it cannot read (an unknown symbol): a connection
between two such units is then checked by their names only.
"""
from __future__ import annotations

import math
import re
from typing import NamedTuple

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class BaseUnit(NamedTuple):
    kg: int = 0
    m: int = 0
    s: int = 0
    A: int = 0
    K: int = 0
    mol: int = 0
    cd: int = 0
    rad: int = 0
    factor: float = 1.0
    offset: float = 0.0

    @property
    def exponents(self) -> tuple[int, ...]:
        return tuple(self[:8])

    def __mul__(self, other: "BaseUnit") -> "BaseUnit":
        return BaseUnit(*(a + b for a, b in zip(self.exponents, other.exponents)),
                        factor=self.factor * other.factor)

    def __pow__(self, n: int) -> "BaseUnit":
        return BaseUnit(*(a * n for a in self.exponents), factor=self.factor ** n)


def _u(factor: float = 1.0, offset: float = 0.0, **exponents) -> BaseUnit:
    return BaseUnit(**exponents, factor=factor, offset=offset)


#: the symbols (SI base and derived units, and the few others of the Modelica Standard Library's
#: SI package that FMUs use), in base units
SYMBOLS: dict[str, BaseUnit] = {
    "kg": _u(kg=1), "g": _u(1e-3, kg=1), "m": _u(m=1), "s": _u(s=1), "A": _u(A=1), "K": _u(K=1),
    "mol": _u(mol=1), "cd": _u(cd=1), "rad": _u(rad=1), "sr": _u(rad=2),
    "N": _u(kg=1, m=1, s=-2), "J": _u(kg=1, m=2, s=-2), "W": _u(kg=1, m=2, s=-3),
    "Pa": _u(kg=1, m=-1, s=-2), "bar": _u(1e5, kg=1, m=-1, s=-2), "Hz": _u(s=-1),
    "C": _u(s=1, A=1), "V": _u(kg=1, m=2, s=-3, A=-1), "Ohm": _u(kg=1, m=2, s=-3, A=-2),
    "F": _u(kg=-1, m=-2, s=4, A=2), "S": _u(kg=-1, m=-2, s=3, A=2), "Wb": _u(kg=1, m=2, s=-2, A=-1),
    "T": _u(kg=1, s=-2, A=-1), "H": _u(kg=1, m=2, s=-2, A=-2), "lm": _u(cd=1, rad=2),
    "lx": _u(cd=1, rad=2, m=-2), "deg": _u(math.pi / 180, rad=1), "degC": _u(1.0, 273.15, K=1),
    "min": _u(60.0, s=1), "h": _u(3600.0, s=1), "d": _u(86400.0, s=1), "l": _u(1e-3, m=3),
    "rev": _u(2 * math.pi, rad=1), "rpm": _u(2 * math.pi / 60, rad=1, s=-1),
    "kn": _u(1852.0 / 3600.0, m=1, s=-1),
}
PREFIXES = {"Y": 1e24, "Z": 1e21, "E": 1e18, "P": 1e15, "T": 1e12, "G": 1e9, "M": 1e6, "k": 1e3,
            "h": 1e2, "da": 1e1, "d": 1e-1, "c": 1e-2, "m": 1e-3, "u": 1e-6, "n": 1e-9, "p": 1e-12,
            "f": 1e-15, "a": 1e-18, "z": 1e-21, "y": 1e-24}
_FACTOR = re.compile(r"([A-Za-z]+)([+-]?\d+)?$")


def _operand(text: str) -> BaseUnit | None:
    if text in SYMBOLS:
        return SYMBOLS[text]
    for prefix in sorted(PREFIXES, key=len, reverse=True):
        rest = text[len(prefix):]
        if text.startswith(prefix) and rest in SYMBOLS and rest != "kg":
            unit = SYMBOLS[rest]
            if unit.offset:
                return None
            return unit._replace(factor=unit.factor * PREFIXES[prefix])
    return None


def _split_outer(text: str, sep: str) -> list[str] | None:
    """``text`` split at ``sep`` outside parentheses (None: unbalanced)."""
    parts, depth, start = [], 0, 0
    for i, c in enumerate(text):
        if c == "(":
            depth += 1
        elif c == ")":
            depth -= 1
            if depth < 0:
                return None
        elif c == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    if depth:
        return None
    parts.append(text[start:])
    return parts


def _expression(text: str) -> BaseUnit | None:
    halves = _split_outer(text, "/")
    if halves is None or len(halves) > 2:
        return None
    numerator = _factors(halves[0], allow_one=True)
    if numerator is None or len(halves) == 1:
        return numerator
    denominator = _factors(halves[1])
    return None if denominator is None else numerator * denominator ** -1


def _factors(text: str, allow_one: bool = False) -> BaseUnit | None:
    if allow_one and text == "1":
        return BaseUnit()
    if text.startswith("(") and text.endswith(")") and _split_outer(text[1:-1], ".") is not None:
        return _expression(text[1:-1])
    parts = _split_outer(text, ".")
    if not parts or any(not p for p in parts):
        return None
    unit = BaseUnit()
    for part in parts:
        if part.startswith("("):
            inner = _expression(part[1:-1]) if part.endswith(")") else None
            if inner is None:
                return None
            unit = unit * inner
            continue
        match = _FACTOR.match(part)
        operand = _operand(match.group(1)) if match else None
        if operand is None:
            return None
        if operand.offset and (len(parts) > 1 or match.group(2)):
            return None           # degC.m makes no sense: an offset unit stands alone
        power = int(match.group(2) or 1)
        unit = (unit * operand ** power) if not operand.offset else operand
    return unit


def base_unit(name: str) -> BaseUnit | None:
    """The SI base units of the unit string ``name`` (module docstring); None if unreadable.
    ``""`` and ``"1"`` are dimensionless."""
    text = (name or "").strip()
    if text in ("", "1"):
        return BaseUnit()
    return _expression(text)


def same_unit(a: "str | BaseUnit | None", b: "str | BaseUnit | None") -> bool:
    """True when a value in one unit means the same in the other: equal exponents, factor and
    offset (to rounding).  Strings are read by :func:`base_unit`; two strings that cannot be
    read are the same only when they are equal."""
    ua = base_unit(a) if isinstance(a, str) else a
    ub = base_unit(b) if isinstance(b, str) else b
    if ua is None or ub is None:
        return ua is None and ub is None and isinstance(a, str) and a == b
    return (ua.exponents == ub.exponents and math.isclose(ua.factor, ub.factor, rel_tol=1e-12)
            and math.isclose(ua.offset, ub.offset, rel_tol=1e-12, abs_tol=1e-12))
