"""A training centre's list of competences, and the skills an exercise assesses.

File (``scenarios/centre/competences.toml`` is the shipped list; a centre passes its own to
``kaxan server --competences FILE``)::

    [[competence]]
    id = "depth-control"           # a-z, 0-9 and '-', 1..64 characters: what exercises name
    title = "Depth control"        # what the logbook shows
    description = "..."            # optional: what a trainee must show

An exercise names the competences it assesses in its ``[exercise]`` section
(:mod:`kaxan.runner.formats.exercise`): ``competences = ["depth-control"]``.  A passed attempt
of that exercise shows them; the trainee's page of ``kaxan server`` is the logbook of which
competence was shown by which attempt, and when.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..common.config import read_toml, tables
from ..common.errors import InputError
from ..common.paths import SCENARIOS

DEFAULT_FILE = SCENARIOS / "centre" / "competences.toml"
ID_PATTERN = re.compile(r"[a-z0-9](?:[a-z0-9-]{0,62}[a-z0-9])?\Z")
MAX_COMPETENCES = 200


class CompetenceError(InputError, ValueError):
    """A competence list or an exercise's competences that cannot be used (names file and key)."""


@dataclass(frozen=True)
class Competence:
    id: str
    title: str
    description: str = ""


def is_competence_id(value) -> bool:
    return isinstance(value, str) and bool(ID_PATTERN.match(value))


def load_competences(path: str | Path | None = None) -> list[Competence]:
    """The competences of a list file, in its order; CompetenceError naming file and entry."""
    path = Path(path) if path is not None else DEFAULT_FILE
    doc = read_toml(path, CompetenceError, missing="no such competence list")
    unknown = sorted(set(doc) - {"competence"})
    if unknown:
        raise CompetenceError(f"{path}: unknown key(s) {', '.join(unknown)} (a list of [[competence]] tables)")
    entries = tables(doc, "competence", str(path), CompetenceError)
    if not entries:
        raise CompetenceError(f"{path}: no [[competence]] in the list")
    if len(entries) > MAX_COMPETENCES:
        raise CompetenceError(f"{path}: {len(entries)} competences, at most {MAX_COMPETENCES}")
    out, seen = [], set()
    for i, e in enumerate(entries, start=1):
        where = f"{path}: [[competence]] #{i}"
        extra = sorted(set(e) - {"id", "title", "description"})
        if extra:
            raise CompetenceError(f"{where}: unknown key(s) {', '.join(extra)} (id, title, description)")
        cid, title, desc = e.get("id"), e.get("title"), e.get("description", "")
        if not is_competence_id(cid):
            raise CompetenceError(f"{where} id: a-z, 0-9 and '-' (1..64 characters), got {cid!r}")
        if cid in seen:
            raise CompetenceError(f"{where} id: {cid!r} is listed twice")
        if not isinstance(title, str) or not 1 <= len(title.strip()) <= 120:
            raise CompetenceError(f"{where} title: a text of 1..120 characters is required")
        if not isinstance(desc, str) or len(desc) > 2000:
            raise CompetenceError(f"{where} description: a text of at most 2000 characters")
        seen.add(cid)
        out.append(Competence(cid, title.strip(), desc.strip()))
    return out
