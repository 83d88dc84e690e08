"""Trainee records: every exercise attempt in a database (SQLAlchemy 2, any of SQLite or
PostgreSQL), the schema's migrations (Alembic, shipped here in ``migrations/``), opening a
database by URL with its schema brought to this version (``db``; default: an SQLite file in the
user's data folder), the tables (``models``), an attempt as it travels and is checked
(``record``: the hostile-input checks of names, fields and files), storing it once and the
questions a training centre asks of its records (``store``: roster, progress matrix, logbook),
instructor and station accounts (``accounts``).

May import ``common`` and ``formats``; used by ``centre`` (the server and the station's side).
"""
