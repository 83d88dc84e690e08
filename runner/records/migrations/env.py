"""Alembic's environment for the records (run by kaxan.runner.records.db, never by an alembic.ini):
the connection and the models' metadata come in ``config.attributes``.  Imported by anything
else (a tool that imports every module of the package) it does nothing."""
from alembic import context


def render_item(kind, obj, autogen_context):
    """Migrations spell the models' UTC timestamps as plain SQL types (they must not import kaxan)."""
    if kind == "type" and type(obj).__name__ == "UTCDateTime":
        return "sa.DateTime(timezone=True)"
    return False


def run() -> None:
    config = context.config
    connection = config.attributes.get("connection")
    if connection is None:      # offline SQL (alembic upgrade --sql) is not used by kaxan
        raise RuntimeError("the records' migrations run through kaxan.runner.records.db.upgrade")
    # batch mode: SQLite alters a table by copying it (ALTER TABLE is limited there)
    context.configure(connection=connection, target_metadata=config.attributes["metadata"],
                      render_as_batch=True, compare_type=True, render_item=render_item)
    with context.begin_transaction():
        context.run_migrations()


try:
    context.config
except AttributeError:          # not run by Alembic
    pass
else:
    run()
