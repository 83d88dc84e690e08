"""The one reader of the simulator's input files (TOML and text): any error names file and key.

Usage::

    from kaxan.runner.common.config import read_toml, read_text, section, tables

    doc = read_toml(path, ScenarioError, missing="no such scenario file")
    axes = section(doc, "axes", f"{path}", ScenarioError)          # a table, or the error
    for i, event in enumerate(tables(doc, "event", f"{path}", MappingError), start=1): ...

:func:`read_toml` accepts only a regular file of at most :data:`MAX_CONFIG_BYTES` (a
directory, ``/dev/zero``, a FIFO are refused before anything is read), decodes it as
strict UTF-8 and parses it with ``tomllib``; a missing file, a permission problem,
bad UTF-8 or binary garbage, a TOML syntax error and nesting too deep for the parser
all raise the caller's ``error`` class with one line that starts with the file name.
:func:`section` and :func:`tables` check the *type* of a section (``axes = 5`` is
not a table), so the code reading a file never meets a wrong-typed one.
"""
from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path

from .errors import InputError

#: no input file of the simulator is anywhere near this; a bigger one is a mistake
MAX_CONFIG_BYTES = 4 * 1024 * 1024


class ConfigError(InputError, ValueError):
    """An input file that cannot be read (the default ``error`` of this module's readers)."""


def regular_file(path: str | Path, error: type[Exception] = ConfigError,
                 missing: str = "no such file", what: str = "file") -> os.stat_result:
    """``os.stat`` of ``path`` if it is a regular file, else ``error`` naming it."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except NotADirectoryError:
        raise error(f"{path}: {missing} (a part of the path is a file)") from None
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None
    except ValueError as exc:         # an embedded NUL byte in the name
        raise error(f"{path!r}: not a valid file name ({exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{path}: is a directory, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{path}: not a regular file (a device, FIFO or socket), not a {what}")
    return st


def read_bytes(path: str | Path, error: type[Exception] = ConfigError, missing: str = "no such file",
               limit: int = MAX_CONFIG_BYTES, what: str = "file") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (errors: see module docstring)."""
    regular_file(path, error, missing, what)
    try:
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise error(f"{path}: larger than {limit // 1024} KiB: not a {what}")
    return data


def decode(data: bytes, path, error: type[Exception] = ConfigError, what: str = "text file") -> str:
    """Strict UTF-8 (a BOM is dropped); NUL bytes or bad UTF-8 -> ``error`` with the position."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise error(f"{path}: line {line}: not UTF-8 text (byte {exc.start}: "
                    f"{data[exc.start:exc.start + 1]!r}); is this a {what}?") from None
    nul = text.find("\0")
    if nul >= 0:
        raise error(f"{path}: line {text.count(chr(10), 0, nul) + 1}: contains a NUL byte; "
                    f"binary data, not a {what}")
    return text


def read_text(path: str | Path, error: type[Exception] = ConfigError, missing: str = "no such file",
              limit: int = MAX_CONFIG_BYTES, what: str = "text file") -> str:
    """A small UTF-8 text file as a string (see :func:`read_bytes`, :func:`decode`)."""
    return decode(read_bytes(path, error, missing, limit, what), path, error, what)


def read_toml(path: str | Path, error: type[Exception] = ConfigError,
              missing: str = "no such file") -> dict:
    """Parse a TOML file; every way it can be unusable raises ``error`` naming the file."""
    text = read_text(path, error, missing, what="TOML file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{path}: not valid TOML: nested too deeply") from None


def section(doc: dict, key: str, where: str, error: type[Exception] = ConfigError,
            default: dict | None = None) -> dict:
    """``doc[key]`` when it is a table (``default``, else {}, when absent), else ``error``."""
    value = doc.get(key, {} if default is None else default)
    if not isinstance(value, dict):
        raise error(f"{where}: {key}: must be a table ([{key}]), got {_short(value)}")
    return value


def tables(doc: dict, key: str, where: str, error: type[Exception] = ConfigError) -> list[dict]:
    """``doc[key]`` when it is an array of tables (``[[key]]``; [] when absent), else ``error``."""
    value = doc.get(key, [])
    if not isinstance(value, list):
        raise error(f"{where}: {key}: must be an array of tables ([[{key}]]), got {_short(value)}")
    for i, item in enumerate(value, start=1):
        if not isinstance(item, dict):
            raise error(f"{where}: [[{key}]] #{i}: must be a table, got {_short(item)}")
    return value


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."
