"""Where the simulator's own files are: the shipped data and, when there is one, the checkout.

Usage::

    from kaxan.runner.common.paths import KAXAN_FMU, EXERCISES, shipped, shown

    fmu = shipped(args.fmu) if args.fmu else KAXAN_FMU   # a user's path, or the default
    print(f"flying {shown(fmu)}")                         # fmus/KaxanROV.fmu, wherever installed

**Shipped data.**  The FMUs, the scenarios and exercises (with their scripted pads), the system
files and the sweep specs are the data packages ``kaxan.data.fmus``, ``kaxan.data.scenarios``,
``kaxan.data.systems`` and ``kaxan.data.sweeps`` (pyproject.toml), found with
``importlib.resources``.  Installed editable (``make setup``) they are the checkout's folders
``fmus/``, ``scenarios/``, ``systems/``, ``sweeps/`` themselves; installed from the wheel they
are its copies under ``site-packages/kaxan/data/``.  Either way the four sit side by side in
:data:`DATA`, so the relative paths between them (a sweep spec's ``../fmus/KaxanROV.fmu``, a
system file's ``source="../fmus/Tether.fmu"``) hold.

**A path a user types** is relative to the current folder.  Only when there is no such file
there and the path names a shipped file (``fmus/KaxanROV.fmu``,
``scenarios/exercises/01-descend-hold.toml``: one of the four folders first) does it mean the
shipped file (:func:`shipped`), so the README's commands work from any folder.  A path inside a
file (a sweep spec's ``fmu``, a system file's ``source``) is relative to that file, with the
same fall-back: a spec of the user's own may say ``fmu = "fmus/KaxanROV.fmu"``.  Nothing is
ever written into :data:`DATA`: outputs go to the current folder (``runs/``,
``sweep-results/``) or where the user says.

**The checkout** (:data:`CHECKOUT`): the repository the package is installed editable from,
or None for an installed wheel.  Only what works on the sources needs it: `kaxan build` (the
Modelica sources in ``modelica/``), `kaxan calibrate --write`, regenerating
``sweeps/RESULTS.md``.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import InputError


class NoSuchFMU(InputError, FileNotFoundError):
    """An FMU file that is not there (exit 2): ``PATH: no such FMU (build it ...)``."""


#: folder name in the checkout (and under DATA) -> its data package
DATA_PACKAGES = {"fmus": "kaxan.data.fmus", "scenarios": "kaxan.data.scenarios",
                 "systems": "kaxan.data.systems", "sweeps": "kaxan.data.sweeps"}


def _folder(package: str) -> Path:
    root = resources.files(package)
    if not isinstance(root, Path):      # imported from a zip: pip and pipx always unpack wheels
        raise ImportError(f"{package} is not a folder on disk ({root}); install the kaxan wheel "
                          "with pip or pipx")
    return root


FMUS = _folder(DATA_PACKAGES["fmus"])
SCENARIOS = _folder(DATA_PACKAGES["scenarios"])
SYSTEMS = _folder(DATA_PACKAGES["systems"])
SWEEPS = _folder(DATA_PACKAGES["sweeps"])
#: the folder holding the four (the checkout, or site-packages/kaxan/data)
DATA = FMUS.parent
EXERCISES = SCENARIOS / "exercises"
PAD_SCRIPTS = SCENARIOS / "pad-scripts"
KAXAN_FMU = FMUS / "KaxanROV.fmu"
#: the repository checkout (Modelica sources beside the FMUs), None for an installed wheel
CHECKOUT: Path | None = DATA if (DATA / "modelica").is_dir() else None
#: code from before the data packages: the checkout, else DATA (which has fmus/, scenarios/,
#: systems/, sweeps/ but no modelica/ or README.md).  New code: the folders above and CHECKOUT.
REPO = CHECKOUT if CHECKOUT is not None else DATA
#: what an installed wheel lacks, for messages: how to get a checkout
GET_CHECKOUT = "clone the simulator's repository and run `make setup` in it"


def shipped(path: str | Path, relative_to: str | Path | None = None) -> Path:
    """``path`` as given when it is absolute or exists, relative to the current folder (or to
    ``relative_to``: the folder of the file that names it, e.g. a sweep spec); else, when it
    names a shipped file (``fmus/...``, ``scenarios/...``, ``systems/...``, ``sweeps/...``),
    that file; else ``path`` as given (so an error names what the user wrote)."""
    p = Path(path)
    here = p if p.is_absolute() or relative_to is None else Path(relative_to) / p
    if p.is_absolute() or here.exists():
        return here
    if p.parts and p.parts[0] in DATA_PACKAGES and ".." not in p.parts and (DATA / p).exists():
        return DATA / p
    return here


def shown(path: str | Path) -> str:
    """A shipped file by its place in the data (``fmus/KaxanROV.fmu``), any other path as given."""
    p = Path(path)
    try:
        rel = p.resolve().relative_to(DATA.resolve())
    except (OSError, ValueError):
        return str(path)
    return rel.as_posix() if rel.parts and rel.parts[0] in DATA_PACKAGES else str(path)


def resolve_fmu(path: str | Path) -> Path:
    """An FMU path a user gave: :func:`shipped`."""
    return shipped(path)


def existing_fmu(path: str | Path) -> Path:
    """:func:`shipped`, and :class:`NoSuchFMU` (an InputError and a FileNotFoundError)
    when it is not a file: what every command says of a missing FMU."""
    p = shipped(path)
    if not p.is_file():
        what = "is a directory, not an FMU" if p.is_dir() else "no such FMU"
        hint = "the FMUs of fmus/ are built by `kaxan build`" if CHECKOUT is not None else \
            f"the shipped FMUs are in {FMUS}"
        raise NoSuchFMU(f"{p}: {what} ({hint})")
    return p
