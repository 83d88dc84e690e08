"""Promises of the README that no other test holds: an internal error is exit 70 in one line
(a traceback only with --debug), an atomic output that fails keeps the previous file, and the
instructor's token file is private (0600 in a 0700 folder) whatever the umask."""
from __future__ import annotations

import os
import stat
import subprocess
import sys
import textwrap

import pytest

from kaxan.runner.common.outputs import OutputError, atomic_output, write_atomic

# a bug planted in one verb's module, then the real `kaxan` entry point (cli.main + sys.exit)
PLANTED_BUG = textwrap.dedent("""
    import sys
    import kaxan.runner.live.plot as plot
    from kaxan.runner import cli

    def main(args):
        return {}["no such key"]          # a bug: KeyError inside the command
    plot.main = main
    sys.exit(cli.main(sys.argv[1:]))
""")


def _kaxan_with_a_bug(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", PLANTED_BUG, *argv], capture_output=True, text=True,
                          timeout=60, env={k: v for k, v in os.environ.items() if k != "KAXAN_DEBUG"})


def test_an_internal_error_is_exit_70_in_one_line():
    proc = _kaxan_with_a_bug("plot", "run.csv")
    assert proc.returncode == 70, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("kaxan plot: internal error: KeyError"), lines[0]
    assert "--debug" in lines[0] and "Traceback" not in proc.stderr


def test_debug_shows_the_traceback_of_an_internal_error():
    proc = _kaxan_with_a_bug("--debug", "plot", "run.csv")
    assert proc.returncode == 70, proc.stderr
    assert "Traceback (most recent call last)" in proc.stderr
    assert 'File "<string>", line 7, in main' in proc.stderr     # the frame of the bug
    assert proc.stderr.strip().splitlines()[-1].startswith("kaxan plot: internal error: KeyError")


def test_a_failed_atomic_output_keeps_the_previous_file(tmp_path):
    target = tmp_path / "card.html"
    target.write_text("the previous card")
    with pytest.raises(RuntimeError, match="half way"):
        with atomic_output(target) as tmp:
            tmp.write_text("half of a new ca")
            raise RuntimeError("the writer failed half way")
    assert target.read_text() == "the previous card"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["card.html"]      # no temporary file left


FULL_DISK = textwrap.dedent("""
    import resource, signal, sys
    from kaxan.runner.common.outputs import OutputError, write_atomic
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)     # EFBIG instead of a kill, as a full disk gives ENOSPC
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
    try:
        write_atomic(sys.argv[1], "x" * 100000)
    except OutputError as exc:
        print(exc)
        sys.exit(2)
""")


def test_an_atomic_output_cut_short_by_the_disk_keeps_the_previous_file(tmp_path):
    """The file system refuses the write half way (a file-size limit, as a full disk would):
    OutputError naming the file, the previous file intact, no temporary file."""
    target = tmp_path / "run.csv"
    target.write_text("previous run\n")
    proc = subprocess.run([sys.executable, "-c", FULL_DISK, str(target)], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert str(target) in proc.stdout and "cannot write" in proc.stdout, proc.stdout
    assert target.read_text() == "previous run\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]


def test_write_atomic_replaces_the_file_when_it_succeeds(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    write_atomic(target, "new")
    assert target.read_text() == "new"
    with pytest.raises(OutputError, match="is a directory"):
        write_atomic(tmp_path, "x")


def test_the_instructor_token_file_is_private_whatever_the_umask(tmp_path, monkeypatch):
    from kaxan.runner.formats import instructor

    monkeypatch.setenv("KAXAN_RUNTIME_DIR", str(tmp_path / "runtime"))
    old = os.umask(0)                  # the most permissive umask: the modes are the code's own
    try:
        path = instructor.write_discovery("127.0.0.1", 47999, "0123abcd")
    finally:
        os.umask(old)
    assert path is not None and path.is_file()
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
    assert instructor.read_discovery(47999)["token"] == "0123abcd"
