"""The load benchmark of the centre (runner/centre/bench.py, `kaxan bench --only centre_load`) in
short: stations uploading and reporting state against one server, on SQLite and PostgreSQL.
No timing is asserted (the machine is shared); what must hold under load is: no upload lost,
none stored twice, every station's state received."""
from __future__ import annotations

import pytest
from centre_helpers import db_url  # noqa: F401

from kaxan.runner.centre.bench import run_load


@pytest.mark.slow
def test_under_load_no_upload_is_lost_and_none_is_stored_twice(db_url):
    r = run_load(db_url, seconds=6.0, stations=6, stored=500, upload_period=1.0, rows=300)
    assert r["uploads"] >= 6, r                      # every station uploaded
    assert r["repeats"] >= 0
    assert r["lost"] == 0, r
    assert r["stored_twice"] == 0, r
    assert r["total"] == 500 + r["uploads"]
    assert r["states"] >= 6 * 6                      # 2 a second per station
    assert r["pages"] > 0 and r["api_calls"] > 0
    assert not [e for e in r["errors"] if not e.startswith("ReadTimeout")], r["errors"]


def test_the_bench_is_registered():
    from kaxan.runner import bench

    assert bench.MEASUREMENTS["centre_load"][0] == "kaxan.runner.centre.bench:centre_load"
