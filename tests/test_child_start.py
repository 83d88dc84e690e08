"""osutil.start_child: a child process started by a command does not get the terminal's Ctrl-C
(it reaches the whole process group; a child Python still importing `site` printed 'Fatal Python
error' and a traceback), and the command itself still gets it, once the child is started.
osutil.result_of_child: the cross-checks' children (libcosim, Ecos, FMPy's SSP master) waited
for: a result larger than a pipe, a crash, a child that hangs."""
import os
import time
import multiprocessing
import signal
import threading

import pytest

from kaxan.runner.common.osutil import result_of_child, start_child


def _report_mask(queue):
    queue.put(sorted(int(s) for s in signal.pthread_sigmask(signal.SIG_BLOCK, [])))


def test_the_child_starts_with_sigint_blocked_and_this_process_keeps_its_mask():
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    child = context.Process(target=_report_mask, args=(queue,))
    before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    start_child(child)
    try:
        assert int(signal.SIGINT) in queue.get(timeout=60)
    finally:
        child.join(timeout=30)
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before
    assert child.exitcode == 0


def test_a_ctrl_c_while_the_child_starts_reaches_this_process_after_it():
    started = []

    class Process:
        def start(self):
            # the terminal's Ctrl-C, mid-start, to this thread (a signal to the process goes to
            # any thread that does not block it: other tests leave threads in this process)
            signal.pthread_kill(threading.get_ident(), signal.SIGINT)
            started.append(True)

    with pytest.raises(KeyboardInterrupt):
        start_child(Process())
    assert started == [True]


def _put_large(queue):
    queue.put(b"x" * (4 << 20))              # 4 MB: far more than a pipe holds


def _crash(queue):
    os._exit(3)


def _hang(queue):
    time.sleep(600)


def test_a_childs_result_larger_than_a_pipe_comes_through():
    """Joined before its queue is read, the child would wait for ever on its feeder."""
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    child = context.Process(target=_put_large, args=(queue,))
    result, timed_out = result_of_child(child, queue, 120.0)
    assert result == b"x" * (4 << 20) and not timed_out and child.exitcode == 0


@pytest.mark.slow
def test_a_child_that_crashes_gives_no_result_and_one_that_hangs_is_killed():
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    crashed = context.Process(target=_crash, args=(queue,))
    assert result_of_child(crashed, queue, 120.0) == (None, False) and crashed.exitcode == 3
    hung = context.Process(target=_hang, args=(queue,))
    start = time.monotonic()
    assert result_of_child(hung, queue, 2.0) == (None, True)
    assert not hung.is_alive() and hung.exitcode == -9 and time.monotonic() - start < 60
