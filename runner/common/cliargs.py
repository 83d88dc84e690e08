"""Argument types for every number on the command line (finite, and within a stated range)
and for every input file (relative to the current folder, else a shipped file).

Usage::

    from kaxan.runner.common.cliargs import input_path, number, integer

    p.add_argument("--scenario", type=input_path)                      # ./x.toml or scenarios/...
    p.add_argument("--duration", type=number(above=0))                 # 0 < x < inf
    p.add_argument("--speed", type=number(at_least=0, at_most=1e6))    # 0 <= x <= 1e6
    p.add_argument("--workers", type=integer(at_least=0, at_most=64))

``nan``, ``inf``, ``-inf`` and ``1e999`` are refused by every :func:`number`, with the
option's name (argparse prefixes it) and the range: ``argument --duration: expected a
finite number > 0, got 'nan'``.  :func:`harden` replaces any plain ``type=float`` left
in a parser by a finite :func:`number`, so no float option can let a NaN through.
:func:`input_path` gives ``scenarios/exercises/01-descend-hold.toml`` its meaning from any
folder of an installed package (:func:`kaxan.runner.common.paths.shipped`).
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from .paths import shipped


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
    return parse


def input_path(text: str) -> Path:
    """An argparse ``type=`` for an input file: ``text`` relative to the current folder, or the
    shipped file it names when there is no such file here (:func:`paths.shipped`).  Whether it
    exists is for the command's reader to say (one line naming the file)."""
    if not text:
        raise argparse.ArgumentTypeError("expected a file name, got ''")
    return shipped(text)


#: any finite float (what ``type=float`` becomes under :func:`harden`)
finite = number()


def harden(parser: argparse.ArgumentParser) -> None:
    """Replace ``type=float`` by :data:`finite` in ``parser`` and all its sub-parsers."""
    for action in parser._actions:
        if action.type is float:
            action.type = finite
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                harden(sub)
