"""`kaxan instructor`: the instructor's console for a running simulation -- an interactive
terminal UI (prompt_toolkit) with the run's live state and the commands, and one-shot calls
for scripts (``kaxan instructor current 0.4 90``).  It talks to the runner's instructor port
(:mod:`kaxan.runner.formats.instructor`: wire format, words, discovery); the runner's end is
:mod:`kaxan.runner.live.instructor`.

Modules: ``client`` (connection, hello with the token, one command and its reply), ``command``
(the verb), ``console`` (the terminal UI).  May import ``kaxan.runner.common`` and
``kaxan.runner.formats``.
"""
