"""``kaxan claims``: every number the docs publish about the model, measured again.

A published number carries a marker right after it, invisible in the rendered page::

    kinetic energy is conserved to 4e-8<!--claim:model.energy_drift--> over 100 s

:mod:`.registry` says for each claim id how it is measured (from the committed FMU, by the
code the tests and commands use: :mod:`kaxan.runner.thesis.agreement`, the thesis-table
sweeps, ``kaxan msd``, ...) and what kind of number it is:

* ``value`` -- the text is the measurement rounded at the precision it is printed with; it
  agrees when they differ by at most one unit of the last printed digit;
* ``bound`` -- the text is an upper bound ("within 0.6 %"): the measurement must not exceed it,
  and the bound must not be more than ``margin`` (default 2) times the measurement, rounded up
  at the printed precision -- an over-cautious claim is as stale as a broken one.

``kaxan claims`` prints each claim beside its measurement (exit status = number of
disagreements); ``--write`` rewrites the published numbers from the measurements (a value
rounded, a bound rounded up), keeping the text around them.  ``tests/test_claims.py`` runs every
claim; the model tests take their tolerances from the published numbers (:func:`published`), so
that a claim and its test cannot drift apart.

A top-level tool like ``bench``. May import anything but ``live``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from ..common.errors import InputError
from ..common.paths import REPO

#: the files whose numbers are claims (relative to the repository)
DOCS = ("README.md", "runner/README.md", "sweeps/README.md", "sweeps/RESULTS.md", "fmus/*.md")
# a sign only where a number starts a term ("±", "= -83.6", "(−0.1"), not in a range "0.03-0.04"
NUMBER = r"(?:(?<![^\s(=|/,:])[-+−])?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+−]?\d+)?"
MARKER = re.compile(rf"(?P<number>{NUMBER})<!--claim:(?P<id>[A-Za-z0-9_.\-]+)-->")
KINDS = ("value", "bound")


class ClaimError(InputError, ValueError):
    """A marker names no claim, a claim is published nowhere, or a number cannot be read."""


@dataclass(frozen=True)
class Claim:
    """One published number: ``measure(fmu)`` gives it again from ``fmu``."""

    id: str
    measure: Callable[[Path], float]
    what: str
    kind: str = "value"
    margin: float = 2.0
    slow: bool = False       # minutes rather than seconds (kaxan claims --fast leaves it out)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"claim {self.id}: kind {self.kind!r} is not one of {KINDS}")


@dataclass(frozen=True)
class Published:
    """Where a claim's number is printed."""

    path: Path
    line: int
    text: str                # the number as printed, e.g. "0.6", "2e-10", "−28.75"

    @property
    def value(self) -> float:
        return float(self.text.replace("−", "-"))

    def where(self) -> str:
        try:
            rel = self.path.relative_to(REPO)
        except ValueError:
            rel = self.path
        return f"{rel}:{self.line}"


@dataclass
class Verdict:
    claim: Claim
    measured: float
    published: list[Published] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


# -- the printed precision ---------------------------------------------------------------------
def unit(text: str) -> float:
    """One unit of the last printed digit: "0.60" -> 0.01, "2e-10" -> 1e-10, "1.5e-3" -> 1e-4,
    "13" -> 1."""
    t = text.replace("−", "-").lstrip("+-")
    mantissa, _, exponent = t.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def render(value: float, like: str, kind: str) -> str:
    """``value`` printed as ``like`` is (same notation and number of digits); a bound rounded
    up.  In e-notation the exponent follows the value: 3.4e-8 printed like "4e-9" is "4e-8"."""
    if not math.isfinite(value):
        return str(value)
    up = kind == "bound"
    t = like.replace("−", "-").lstrip("+-")
    mantissa, e_mark, _ = t.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    scale = 10 ** decimals
    if e_mark and value != 0:
        exp = math.floor(math.log10(abs(value)))
        q = abs(value) / 10.0 ** exp * scale
        n = math.ceil(q - 1e-9) if up and value > 0 else round(q)
        if n >= 10 * scale:                     # 9.96 -> 10.0: one more power of ten
            n, exp = n // 10, exp + 1
        text = f"{'-' if value < 0 else ''}{n / scale:.{decimals}f}e{exp}"
    else:
        u = unit(like)
        n = math.ceil(value / u - 1e-9) if up else round(value / u)
        text = f"{n * u:.{decimals}f}" if not e_mark else f"{0:.{decimals}f}e0"
    if like.startswith("−"):
        text = text.replace("-", "−", 1) if text.startswith("-") else text
    elif like.startswith("+") and not text.startswith("-"):
        text = "+" + text
    return text


def agrees(claim: Claim, measured: float, text: str) -> str | None:
    """None when ``text`` states ``measured`` as the claim's kind says; else why not."""
    if not math.isfinite(measured):
        return f"measured {measured}"
    published = float(text.replace("−", "-"))
    u = unit(text)
    if claim.kind == "value":
        if abs(measured - published) <= u * (1.0 + 1e-9):
            return None
        return f"published {text}, measured {measured:.6g} (as printed: {render(measured, text, 'value')})"
    if measured > published * (1 + 1e-12) + 1e-300:
        return f"published bound {text}, measured {measured:.6g}: the claim does not hold " \
               f"(as printed: {render(measured, text, 'bound')})"
    loosest = float(render(claim.margin * measured, text, "bound").replace("−", "-"))
    if published > loosest * (1 + 1e-9):
        return (f"published bound {text}, measured {measured:.6g}: more than {claim.margin:g} times "
                f"the measurement (as printed: {render(measured, text, 'bound')})")
    return None


# -- the docs --------------------------------------------------------------------------------
def doc_files(root: Path = REPO) -> list[Path]:
    files: list[Path] = []
    for pattern in DOCS:
        files += sorted(root.glob(pattern))
    return [f for f in files if f.is_file()]


def find_published(files: list[Path] | None = None) -> dict[str, list[Published]]:
    """{claim id: where it is printed} for every marker in the docs."""
    found: dict[str, list[Published]] = {}
    for path in files if files is not None else doc_files():
        for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for m in MARKER.finditer(line):
                found.setdefault(m["id"], []).append(Published(path, k, m["number"]))
    return found


def published(claim_id: str) -> float:
    """The number the docs print for ``claim_id`` (the same wherever it is printed); the model
    tests take their tolerances from it.  ClaimError if it is printed nowhere, or differently."""
    places = find_published().get(claim_id)
    if not places:
        raise ClaimError(f"claim {claim_id!r} is published in none of {', '.join(DOCS)}")
    values = {p.value for p in places}
    if len(values) > 1:
        raise ClaimError(f"claim {claim_id!r} is printed as " +
                         ", ".join(f"{p.text} ({p.where()})" for p in places))
    return values.pop()


def rewrite(verdicts: list[Verdict]) -> list[str]:
    """Replace each published number by its measurement as printed; the changes as lines."""
    changes: list[str] = []
    by_file: dict[Path, list[tuple[Published, str]]] = {}
    v_id: dict[int, str] = {}            # which claim each place belongs to (a line may hold several)
    for v in verdicts:
        if v.ok:
            continue
        for p in v.published:            # every place of a claim that disagrees, or is printed differently
            new = render(v.measured, p.text, v.claim.kind)
            if new != p.text:
                by_file.setdefault(p.path, []).append((p, new))
                v_id[id(p)] = v.claim.id
    from ..common.outputs import write_atomic

    for path, edits in by_file.items():
        lines = path.read_text(encoding="utf-8").split("\n")
        for p, new in edits:
            line = lines[p.line - 1]
            marker = next(m for m in MARKER.finditer(line) if m["number"] == p.text and m["id"] == v_id[id(p)])
            lines[p.line - 1] = line[:marker.start()] + new + line[marker.start() + len(p.text):]
            changes.append(f"{p.where()}: {p.text} -> {new}")
        write_atomic(path, "\n".join(lines))
    return changes


def check(claims, fmu: Path, files: list[Path] | None = None, log=None) -> list[Verdict]:
    """Measure every claim in ``claims`` and compare it with where it is published."""
    from ..thesis.agreement import close_runners

    places = find_published(files)
    verdicts = []
    try:
        for claim in claims:
            if log is not None:
                log(f"measuring {claim.id} ...")
            verdicts.append(_verdict(claim, float(claim.measure(fmu)), places.get(claim.id, [])))
    finally:                # also Ctrl-C / SIGTERM: the FMUs the measurements unpacked go
        close_runners()
    return verdicts


def _verdict(claim, measured: float, published: list) -> Verdict:
    v = Verdict(claim, measured, published)
    if not v.published:
        v.problems.append("published nowhere (no <!--claim:%s--> marker)" % claim.id)
    for p in v.published:
        why = agrees(claim, measured, p.text)
        if why:
            v.problems.append(f"{p.where()}: {why}")
    same_precision: dict[float, set] = {}
    for p in v.published:           # the same precision twice must be the same text
        same_precision.setdefault(round(math.log10(unit(p.text))), set()).add(p.text.replace("−", "-"))
    if any(len(texts) > 1 for texts in same_precision.values()):
        v.problems.append("printed differently: " + ", ".join(f"{p.text} ({p.where()})" for p in v.published))
    return v


def unknown_markers(claims, files: list[Path] | None = None) -> list[str]:
    """Markers in the docs that name no claim of ``claims``."""
    known = {c.id for c in claims}
    return [f"{p.where()}: <!--claim:{cid}--> names no claim"
            for cid, places in find_published(files).items() if cid not in known for p in places]
