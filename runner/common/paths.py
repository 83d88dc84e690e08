"""Where the checkout keeps what the code reads and writes besides its own package: the FMUs,
the Modelica sources, the sweep specs.  (The package is installed editable from the checkout;
a command given a relative FMU path also looks for it here.)"""
from __future__ import annotations

from pathlib import Path

from .errors import InputError


class NoSuchFMU(InputError, FileNotFoundError):
    """An FMU file that is not there (exit 2): ``PATH: no such FMU (build it ...)``."""

REPO = Path(__file__).resolve().parents[2]
FMUS = REPO / "fmus"
KAXAN_FMU = FMUS / "KaxanROV.fmu"


def resolve_fmu(path: str | Path) -> Path:
    """``path`` as given when it exists (or is absolute), else relative to the checkout
    (so ``fmus/KaxanROV.fmu`` works from any working directory), else as given."""
    p = Path(path)
    if p.exists() or p.is_absolute():
        return p
    alt = REPO / p
    return alt if alt.exists() else p


def existing_fmu(path: str | Path) -> Path:
    """:func:`resolve_fmu`, and :class:`NoSuchFMU` (an InputError and a FileNotFoundError)
    when it is not a file: what every command says of a missing FMU."""
    p = resolve_fmu(path)
    if not p.is_file():
        what = "is a directory, not an FMU" if p.is_dir() else "no such FMU"
        raise NoSuchFMU(f"{p}: {what} (the FMUs of fmus/ are built by `kaxan build`)")
    return p
