"""The training centre around the simulator: ``kaxan server`` (``command``) serves the records
(:mod:`kaxan.runner.records`) as a JSON API and as the instructor's pages (``server``,
``views``, ``templates/``, ``static/``), and keeps the link to the stations flying now
(``hub``); the station's side (``station``) hands each finished or interrupted attempt of
``kaxan run --trainee NAME`` to the local records or, with ``--server URL``, to an upload queue
on disk (``outbox``) that a background thread empties into the server, and relays the server's
instructor commands to the run's own instructor port (``link``).  ``bench`` is the load
benchmark of ``kaxan bench --only centre_load``.

May import ``common``, ``formats``, ``records`` and ``instructor`` (the instructor port's
client); ``live`` imports it (the hand-over after the report card), and ``cli`` and ``bench``.
"""
