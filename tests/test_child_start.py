"""osutil.start_child: a child process started by a command does not get the terminal's Ctrl-C
(it reaches the whole process group; a child Python still importing `site` printed 'Fatal Python
error' and a traceback), and the command itself still gets it, once the child is started."""
import multiprocessing
import signal
import threading

import pytest

from kaxan.runner.common.osutil import start_child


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
