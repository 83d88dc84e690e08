"""CI's skip policy, a pytest plugin (tests/conftest.py loads it): with KAXAN_STRICT_SKIPS=1 every
skip must match a line of the allow-list (tests/skips-allowed.txt, or $KAXAN_SKIPS_ALLOWED), else
the run fails and lists the skips.  A short, reviewed list: a tool CI can install belongs in
tools/system-packages.txt, not here."""
from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

SKIPS_ALLOWED = Path(__file__).resolve().parent / "skips-allowed.txt"
_SKIPS: list = []        # (node id, reason) of every skipped test of this run


def allowed_skip_patterns(path: Path | None = None) -> list:
    """The allow-list's regular expressions (one per line; '#' comments and blank lines skipped)."""
    path = Path(os.environ.get("KAXAN_SKIPS_ALLOWED", "") or path or SKIPS_ALLOWED)
    lines = path.read_text(encoding="utf-8").splitlines() if path.is_file() else []
    return [re.compile(ln.strip()) for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]


def _reason(report) -> str:
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2]).removeprefix("Skipped: ")
    return str(longrepr)


def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        _SKIPS.append((report.nodeid, _reason(report)))


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    if os.environ.get("KAXAN_STRICT_SKIPS", "") in ("", "0"):
        return
    patterns = allowed_skip_patterns()
    unlisted = [(node, why) for node, why in _SKIPS if not any(p.search(f"{node}: {why}") for p in patterns)]
    if not unlisted:
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.ensure_newline()
    write = reporter.write_line if reporter is not None else print
    write(f"KAXAN_STRICT_SKIPS: {len(unlisted)} skip(s) not in the allow-list:")
    for node, why in unlisted:
        write(f"  {node}: {why}")
    session.exitstatus = pytest.ExitCode.TESTS_FAILED
