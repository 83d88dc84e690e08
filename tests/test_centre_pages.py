"""The instructor's pages in a real browser: Debian's chromium (/usr/bin/chromium, installed by
tools/system-packages.txt) driven by Playwright, against `kaxan server` in a child process.

Each test loads pages, follows links and checks what a person sees; the screenshots are written
to $KAXAN_SCREENSHOTS (default: the test's tmp folder) for a person to look at."""
from __future__ import annotations

import json
import os
import shutil
import threading
import time
from pathlib import Path

import httpx
import pytest
from centre_helpers import ServerProcess, flown, record_of, small_telemetry, synthetic_record  # noqa: F401

pytestmark = pytest.mark.slow      # a browser and a server per module (make test-fast leaves it out)

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if not Path(CHROMIUM).is_file():
        pytest.skip(f"no {CHROMIUM} (apt-get install chromium; tools/system-packages.txt lists it)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install -e '.[test]')")
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(str(profile), executable_path=CHROMIUM, headless=True,
                                                   args=FLAGS, viewport={"width": 1280, "height": 900},
                                                   accept_downloads=True)
        yield ctx
        ctx.close()


def _shot(page, tmp_path, name):
    folder = Path(os.environ.get("KAXAN_SCREENSHOTS", tmp_path))
    folder.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(folder / f"{name}.png"), full_page=True)


def _put(url, rec, files, **kw):
    r = httpx.put(f"{url}/api/attempts/{rec['id']}", data={"record": json.dumps(rec)},
                  files={k: (k, v) for k, v in files.items()}, **kw)
    assert r.status_code == 201, r.text


@pytest.fixture
def server(tmp_path):
    env = dict(os.environ, KAXAN_DATA_DIR=str(tmp_path / "server"))
    s = ServerProcess(f"sqlite:///{tmp_path / 'server.sqlite'}", env)
    yield s
    s.stop()


def test_roster_trainee_logbook_attempt_card_and_download(browser, server, flown, tmp_path):
    import datetime as dt

    rec, files = record_of(flown, trainee="Ana García", station="sim-1")
    _put(server.url, rec, files)
    t0 = dt.datetime(2026, 5, 4, 9, 0, tzinfo=dt.timezone.utc)
    for k, (result, score) in enumerate([("FAIL", 0.0), ("PASS", 55.0), ("PASS", 71.0)]):
        _put(server.url, synthetic_record("bob", exercise="Pass the gates", result=result, score=score,
                                          started=t0 + dt.timedelta(hours=k), competences=("navigation",)),
             {"telemetry": small_telemetry()})
    page = browser.new_page()
    page.goto(server.url + "/")
    assert page.title().startswith("Trainees")
    rows = page.locator("#roster tbody tr")
    assert rows.count() == 2
    assert rows.nth(0).locator("td").nth(0).inner_text() == "Ana García"
    assert rows.nth(1).locator("td").nth(1).inner_text() == "3"             # bob's attempts
    _shot(page, tmp_path, "roster")
    page.get_by_role("link", name="Ana García").click()
    page.wait_for_url("**/trainees/**")
    assert page.locator("h1").inner_text() == "Ana García"
    depth = page.locator("#logbook tr", has_text="Depth control")
    assert "✔" in depth.inner_text() and "Descend and hold 8 m" in depth.inner_text()
    assert "not yet" in page.locator("#logbook tr", has_text="Landing on the seabed").inner_text()
    _shot(page, tmp_path, "trainee")
    depth.get_by_role("link").click()
    page.wait_for_url(f"**/attempts/{rec['id']}")
    assert page.locator("p.result").inner_text().startswith("PASS")
    assert f"{flown['card'].score.total:.1f} / 100" in page.locator("h2", has_text="Score").inner_text()
    assert page.locator("#terms tbody tr").count() == len(flown["card"].score.terms)
    img = page.locator("img.card")
    img.scroll_into_view_if_needed()
    assert page.evaluate("document.querySelector('img.card').naturalWidth") > 500     # the plots loaded
    _shot(page, tmp_path, "attempt")
    with page.expect_download() as d:
        page.get_by_role("link", name="Telemetry CSV").click()
    saved = tmp_path / "download.csv"
    d.value.save_as(saved)
    assert saved.read_bytes() == flown["csv"].read_bytes()
    page.goto(server.url + "/progress")
    cell = page.locator("#progress tbody tr", has_text="bob").locator("td.cell").nth(1)
    assert "✔ 71.0" in cell.inner_text() and "3 attempts" in cell.inner_text()
    assert "▲" in cell.locator(".trend").inner_text()                    # 0, 55, 71: getting better
    assert page.locator("#progress tbody tr", has_text="Ana García").locator("td.cell.passed").count() == 1
    _shot(page, tmp_path, "progress")
    page.close()


class FakeStation(threading.Thread):
    """A station's live link as runner/centre/link.py speaks it: states every 0.2 s, replies to
    commands (refuses 'freeze', as a run without a pause would not)."""

    def __init__(self, url):
        super().__init__(daemon=True)
        self.url = url.replace("http://", "ws://") + "/api/stations/link"
        self.stop = threading.Event()
        self.commands = []

    def run(self):
        from websockets.sync.client import connect

        with connect(self.url) as ws:
            ws.send(json.dumps({"type": "hello", "version": 1, "station": "sim-9", "trainee": "carla",
                                "instructor": True}))
            ws.recv(timeout=5)
            t = 10.0
            while not self.stop.is_set():
                ws.send(json.dumps({"type": "state", "state": {
                    "t": t, "name": "Descend and hold 8 m", "state": "running", "input": "pad", "z": 5.2,
                    "depth_ref": 8.0, "heading": 12.0, "exercise": {"state": "running", "objective": "Hold 8.0 m",
                                                                    "progress": "held 0/30 s", "time_limit": 90.0},
                    "events": [[3.0, "hold", "<b>heading hold on</b>"]]}}))
                t += 0.2
                try:
                    msg = json.loads(ws.recv(timeout=0.2))
                except TimeoutError:
                    continue
                if msg.get("type") == "command":
                    self.commands.append(msg["command"])
                    ok = msg["command"]["command"] != "freeze"
                    ws.send(json.dumps({"type": "reply", "id": msg["id"], "reply": {
                        "ok": ok, "t": t, "text": "current 0.40 m/s towards 090° over 10 s"} if ok else
                        {"ok": False, "error": "freeze: refused by the station"}}))


def test_the_stations_page_is_live_and_sends_commands(browser, server, tmp_path):
    page = browser.new_page()
    page.goto(server.url + "/stations")
    page.wait_for_selector("#no-stations:not([hidden])")
    station = FakeStation(server.url)
    station.start()
    try:
        card = page.locator("section.station[data-station='sim-9']")
        card.wait_for(timeout=10000)                              # it appeared without a reload
        from playwright.sync_api import expect

        expect(card.locator(".who")).to_have_text("trainee carla")
        expect(card.locator(".badge")).to_have_text("RUNNING")
        first = card.locator(".time").inner_text()
        page.wait_for_function("t => document.querySelector(\"section.station .time\").textContent !== t",
                               arg=first, timeout=10000)          # updated live
        left = card.locator(".left").inner_text()
        assert left.startswith("1:1")                             # 90 s limit - ~10 s flown
        assert card.locator(".events li").inner_text() == "3.0 s hold: <b>heading hold on</b>"   # text, not markup
        card.locator("input[name=command]").fill("current 0.4 90")
        card.get_by_role("button", name="Send").click()
        reply = card.locator(".reply")
        page.wait_for_function("() => document.querySelector('section.station .reply').textContent.startsWith('done')")
        assert "current 0.40 m/s towards 090°" in reply.inner_text()
        card.locator("input[name=command]").fill("fault 9 stuck")
        card.get_by_role("button", name="Send").click()
        page.wait_for_function("() => document.querySelector('section.station .reply').textContent.startsWith('refused')")
        assert "thruster must be 1, 2, 3 or 4" in reply.inner_text()     # checked by the server, never sent
        card.locator("input[name=command]").fill("freeze on")
        card.get_by_role("button", name="Send").click()
        page.wait_for_function("() => document.querySelector('section.station .reply').textContent.includes('station')")
        assert "refused by the station" in reply.inner_text()
        _shot(page, tmp_path, "stations")
        assert [c["command"] for c in station.commands] == ["current", "freeze"]
    finally:
        station.stop.set()
        station.join(5)
    page.wait_for_function("() => document.querySelector('section.station .badge').textContent === 'OFFLINE'")
    page.close()


def test_with_logins_the_pages_ask_for_one(browser, tmp_path):
    env = dict(os.environ, KAXAN_DATA_DIR=str(tmp_path / "server"), KAXAN_PASSWORD="correct horse")
    db = f"sqlite:///{tmp_path / 'server.sqlite'}"
    import subprocess

    from centre_helpers import KAXAN

    subprocess.run(KAXAN + ["server", "--db", db, "--add-instructor", "maria"], env=env, check=True,
                   capture_output=True, stdin=subprocess.DEVNULL)
    s = ServerProcess(db, env, extra=["--auth"])
    try:
        page = browser.new_page()
        page.goto(s.url + "/progress")
        page.wait_for_url("**/login?next=/progress")
        page.fill("input[name=name]", "maria")
        page.fill("input[name=password]", "wrong")
        page.get_by_role("button", name="Log in").click()
        assert "wrong name or password" in page.locator("p.error").inner_text()
        page.fill("input[name=name]", "maria")
        page.fill("input[name=password]", "correct horse")
        page.get_by_role("button", name="Log in").click()
        page.wait_for_url("**/progress")
        assert "maria" in page.locator("header .who").inner_text()
        _shot(page, tmp_path, "progress-logged-in")
        page.get_by_role("button", name="Log out").click()
        page.wait_for_url("**/login")
        page.close()
    finally:
        s.stop()
    shutil.rmtree(tmp_path / "server", ignore_errors=True)
