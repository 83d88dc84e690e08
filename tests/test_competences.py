"""The centre's competence list (runner/formats/competences.py) and the exercises' competences."""
from __future__ import annotations

from pathlib import Path

import pytest

from kaxan.runner.formats.competences import CompetenceError, load_competences
from kaxan.runner.formats.scenario import ScenarioError, load_scenario

REPO = Path(__file__).resolve().parent.parent
EXERCISES = sorted((REPO / "scenarios" / "exercises").glob("*.toml"))


def test_every_shipped_exercise_assesses_listed_competences_and_every_one_is_assessed():
    listed = {c.id for c in load_competences()}
    assessed = set()
    for path in EXERCISES:
        named = load_scenario(path).exercise.competences
        assert named, f"{path.name} names no competence"
        assert set(named) <= listed, f"{path.name}: {set(named) - listed} not in the list"
        assessed |= set(named)
    assert assessed == listed


@pytest.mark.parametrize("text, says", [
    ("", "no [[competence]]"),
    ("[[competence]]\nid = 'Depth Control'\ntitle = 'x'\n", "id"),
    ("[[competence]]\nid = 'a'\ntitle = 'x'\n[[competence]]\nid = 'a'\ntitle = 'y'\n", "twice"),
    ("[[competence]]\nid = 'a'\n", "title"),
    ("[[competence]]\nid = 'a'\ntitle = 'x'\nlevel = 3\n", "unknown key"),
    ("competence = 5\n", "competence"),
    ("[[competence]]\nid = '../a'\ntitle = 'x'\n", "id"),
])
def test_a_broken_competence_list_is_one_line_naming_the_file(tmp_path, text, says):
    p = tmp_path / "list.toml"
    p.write_text(text)
    with pytest.raises(CompetenceError) as e:
        load_competences(p)
    assert str(p) in str(e.value) and says in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("value", ['"depth-control"', '["Depth"]', '["a", "a"]', '[1]', '["../x"]'])
def test_an_exercise_with_bad_competences_is_refused_naming_the_key(tmp_path, value):
    src = (REPO / "scenarios" / "exercises" / "01-descend-hold.toml").read_text()
    p = tmp_path / "ex.toml"
    p.write_text(src.replace('competences = ["depth-control"]', f"competences = {value}"))
    with pytest.raises(ScenarioError, match=r"\[exercise\] competences"):
        load_scenario(p)
