"""One key map, no key with two meanings, the same map in the README and in the F1 help."""
from __future__ import annotations

import pytest

from kaxan.runner.controls import keymap
from kaxan.runner.controls.gamepad import available_mappings, load_mapping
from runner_helpers import REPO


@pytest.mark.parametrize("mode", [keymap.LIVE, keymap.REPLAY])
def test_no_key_is_bound_twice_in_a_mode(mode):
    seen = {}
    for b in keymap.bindings(mode):
        for key in b.keys:
            assert key not in seen, f"{key!r}: {seen.get(key)} and {b.action} in {mode}"
            seen[key] = b.action
    assert keymap.key_table(mode) == seen
    actions = [b.action for b in keymap.BINDINGS]
    assert len(actions) == len(set(actions))


def test_every_key_name_is_a_pygame_key_and_the_old_clashes_are_gone():
    pygame = pytest.importorskip("pygame")
    pygame.display.init()
    for b in keymap.BINDINGS:
        for key in b.keys:
            assert pygame.key.key_code(key) > 0
    live = keymap.key_table(keymap.LIVE)
    # the first trainee's clashes: Q quit vs orbit, H HUD vs heading hold, R reset vs shallower,
    # arrows camera vs thrust
    assert live["q"] == "orbit-" and live["h"] == "toggle_heading_hold" and live["r"] == "depth-"
    assert live["up"] == "surge+" and live["escape"] == "menu"
    assert "rewind" in live.values()            # the slot for the runner's checkpoints


@pytest.mark.parametrize("name", available_mappings())
def test_each_pad_mapping_gives_every_button_one_action(name):
    m = load_mapping(name)                      # the loader refuses a button bound twice
    assert len(set(m.buttons.values())) == len(m.buttons)
    assert {"reset_camera", "heading_hold", "menu", "help", "rewind", "next_view"} <= set(m.buttons.values())


def test_the_readme_carries_the_key_map():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert keymap.markdown_table(keymap.LIVE) in text
    assert keymap.markdown_table(keymap.REPLAY) in text
