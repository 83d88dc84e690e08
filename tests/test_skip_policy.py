"""CI's skip policy (tests/skip_policy.py): a skip not in the allow-list fails a strict run."""
from __future__ import annotations

import os
import subprocess
import sys

from conftest import REPO

SKIPPING = '''
import pytest

def test_needs_a_tool():
    pytest.skip("missing tool: frobnicate (Debian package frobnicate)")

def test_fine():
    assert True
'''


def _pytest(tmp_path, strict: bool, allowed: str):
    (tmp_path / "test_skipping.py").write_text(SKIPPING)
    (tmp_path / "allowed.txt").write_text(allowed)
    env = dict(os.environ, PYTHONPATH=str(REPO / "tests"), KAXAN_SKIPS_ALLOWED=str(tmp_path / "allowed.txt"),
               KAXAN_STRICT_SKIPS="1" if strict else "0")
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "skip_policy", "-p", "no:cacheprovider",
                           "--rootdir", str(tmp_path), str(tmp_path / "test_skipping.py")],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)


def test_an_unlisted_skip_fails_a_strict_run_and_names_itself(tmp_path):
    proc = _pytest(tmp_path, strict=True, allowed="# nothing allowed\n")
    assert proc.returncode == 1, proc.stdout
    assert "1 skip(s) not in the allow-list" in proc.stdout
    assert "test_needs_a_tool: missing tool: frobnicate" in proc.stdout


def test_a_listed_skip_passes_and_a_lenient_run_ignores_the_list(tmp_path):
    assert _pytest(tmp_path, strict=True, allowed="test_needs_a_tool: missing tool: frobnicate\n").returncode == 0
    assert _pytest(tmp_path, strict=False, allowed="").returncode == 0


def test_the_allow_list_is_short_and_every_entry_says_why():
    lines = (REPO / "tests" / "skips-allowed.txt").read_text(encoding="utf-8").splitlines()
    entries = [k for k, ln in enumerate(lines) if ln.strip() and not ln.startswith("#")]
    assert len(entries) <= 5
    for k in entries:                       # a comment right above each entry (or its group)
        above = [ln for ln in lines[:k] if ln.strip()]
        assert above and (above[-1].startswith("#") or lines[k - 1].strip() and not lines[k - 1].startswith("#"))
