"""Argument types for every number, path and word on the command line: checked before anything
runs; an input file is relative to the current folder, else a shipped file.

Usage::

    from kaxan.runner.common.cliargs import input_path, number, integer, path

    p.add_argument("--scenario", type=input_path)                      # ./x.toml or scenarios/...
    p.add_argument("--duration", type=number(above=0, at_most=1e9))    # 0 < x <= 1e9
    p.add_argument("--speed", type=number(at_least=0, at_most=1e6))    # 0 <= x <= 1e6
    p.add_argument("--workers", type=integer(at_least=0, at_most=64))
    p.add_argument("--telemetry", type=path())                         # a pathlib.Path

``nan``, ``inf``, ``-inf`` and ``1e999`` are refused by every :func:`number`, with the
option's name (argparse prefixes it) and the range: ``argument --duration: expected a
finite number > 0, got 'nan'``.  :func:`path` refuses an empty name (``--telemetry ''``
would otherwise mean the current folder), one with a control character (a newline would
split the one-line error that names it) and one longer than the system allows.
:func:`input_path` is a :func:`path` (the same checks) that gives
``scenarios/exercises/01-descend-hold.toml`` its meaning from any folder of an installed
package (:func:`kaxan.runner.common.paths.shipped`).
:func:`harden` makes the parser keep these rules whatever a module declared: a plain
``type=float`` becomes a finite :func:`number`, ``type=Path`` a :func:`path`, and an option
without a type (a name, an address, a word) a :func:`text`, which refuses the empty string
and control characters too.
"""
from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from .paths import shipped

#: longest path and file name (bytes) any command accepts (Linux' PATH_MAX and NAME_MAX)
MAX_PATH_BYTES = 4095
MAX_NAME_BYTES = 255

def _describe(above, at_least, below, at_most) -> str:
    parts = []
    if above is not None:
        parts.append(f"> {above:g}")
    if at_least is not None:
        parts.append(f">= {at_least:g}")
    if below is not None:
        parts.append(f"< {below:g}")
    if at_most is not None:
        parts.append(f"<= {at_most:g}")
    return " and ".join(parts)


def number(*, above: float | None = None, at_least: float | None = None,
           below: float | None = None, at_most: float | None = None):
    """An argparse ``type=``: a finite float within the given bounds (each optional)."""
    bounds = _describe(above, at_least, below, at_most)
    want = "a finite number" + (f" {bounds}" if bounds else "")

    def parse(text: str) -> float:
        try:
            value = float(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"expected {want}, got {text!r}") from None
        ok = math.isfinite(value)
        ok = ok and (above is None or value > above) and (at_least is None or value >= at_least)
        ok = ok and (below is None or value < below) and (at_most is None or value <= at_most)
        if not ok:
            raise argparse.ArgumentTypeError(f"expected {want}, got {text!r}")
        return value

    parse.__name__ = "number"       # argparse names the type in its fallback message
    parse.bounds = (above if above is not None else at_least, below if below is not None else at_most)
    return parse


def integer(*, at_least: int | None = None, at_most: int | None = None):
    """An argparse ``type=``: an integer within the given bounds (each optional)."""
    bounds = _describe(None, at_least, None, at_most)
    want = "an integer" + (f" {bounds}" if bounds else "")

    def parse(text: str) -> int:
        try:
            value = int(str(text).strip(), 10)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"expected {want}, got {text!r}") from None
        if (at_least is not None and value < at_least) or (at_most is not None and value > at_most):
            raise argparse.ArgumentTypeError(f"expected {want}, got {text!r}")
        return value

    parse.__name__ = "integer"
    parse.bounds = (at_least, at_most)
    return parse


def _control_character(text: str) -> str | None:
    """The first control character of ``text`` (as repr), or None."""
    for c in text:
        if ord(c) < 0x20 or ord(c) == 0x7F:
            return repr(c)
    return None


def text(value: str) -> str:
    """An argparse ``type=`` for a word, a name or an address: not empty, no control characters."""
    if not value.strip():
        raise argparse.ArgumentTypeError(f"expected a value, got {value!r}")
    bad = _control_character(value)
    if bad:
        raise argparse.ArgumentTypeError(f"{value!r} contains the control character {bad}")
    return value


def _checked_path(value: str, what: str) -> Path:
    if not value.strip():
        raise argparse.ArgumentTypeError(f"expected a {what}, got {value!r} (an empty name)")
    bad = _control_character(value)
    if bad:
        raise argparse.ArgumentTypeError(f"{value!r}: a {what} with the control character {bad}")
    raw = os.fsencode(value)
    if len(raw) > MAX_PATH_BYTES or any(len(part) > MAX_NAME_BYTES for part in raw.split(b"/")):
        raise argparse.ArgumentTypeError(
            f"{value[:60]!r}...: a {what} longer than this system allows "
            f"({MAX_PATH_BYTES} bytes, {MAX_NAME_BYTES} a part)")
    return Path(value)


def path(what: str = "path"):
    """An argparse ``type=``: a file or folder name as a :class:`pathlib.Path` -- not empty,
    no control characters, within :data:`MAX_PATH_BYTES` (each part within
    :data:`MAX_NAME_BYTES`).  Whether it exists is the reader's to say (it names the file)."""

    def parse(value: str) -> Path:
        return _checked_path(value, what)

    parse.__name__ = "path"
    return parse


def input_path(value: str) -> Path:
    """An argparse ``type=`` for an input file: a :func:`path` (the same checks), relative to
    the current folder, or the shipped file it names when there is no such file here
    (:func:`paths.shipped`).  Whether it exists is for the command's reader to say (one line
    naming the file)."""
    return shipped(_checked_path(value, "file name"))


#: any finite float (what ``type=float`` becomes under :func:`harden`)
finite = number()


def harden(parser: argparse.ArgumentParser) -> None:
    """In ``parser`` and all its sub-parsers: ``type=float`` -> :data:`finite`, ``type=Path``
    -> :func:`path`, no type -> :func:`text` (options that take a value)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                harden(sub)
            continue
        if action.nargs == 0:            # a flag (store_true, --help ...): takes no value
            continue
        if action.type is float:
            action.type = finite
        elif action.type is Path:
            action.type = path()
        elif action.type is None or action.type is str:
            action.type = text
