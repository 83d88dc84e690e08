"""Head-up display for a pilot, over the 3D view (thesis GUI §3.6.1, Fig. 3.42-3.45).

Usage::

    hud = Hud(ctx, (1280, 720))
    hud.draw(fbo, HudInfo(state=msg, link="LIVE 127.0.0.1:47800", link_ok=True, session=status))

Drawn with pygame into a transparent surface, uploaded and blended over the frame.  Panels
(:func:`layout`; a test checks that none overlaps another from 640x480 to 2560x1440):

* ``status`` (top left, "nav"): depth z and Z_d, altitude above the seabed (the FMU's; in red
  with SEABED or LEG and the contact force while it touches), heading psi and
  psi_d as compass readings (always 000-359°), roll/pitch, x/y, the hold LEDs (green on, red
  off; Fig. 3.43b) and what the lateral stick does now.  Depth and heading are what the
  sensors say: with an instructor's sensor bias they read off by it, as a real gauge would.
  When the scenario flies by the instruments (``[sensors] hud = true``: the runner's sensor
  datagram says so) depth, altitude, heading and the compass are the pilot's sensors'
  readings with their noise and failures (FAIL, no echo, ---), and the DVL's velocity over
  ground takes the place of x/y, which a pilot does not have;
* ``tape`` (top centre): heading tape with the set-point psi_d (orange) and the bearing to the
  exercise target (cyan);
* ``link`` (top right): input source (PAD / KEYBOARD / FAILSAFE in red), link status, time,
  real-time factor, frames/s, RUNNING / PAUSED;
* ``exercise`` (right): exercise, timer, objective, progress, distance and bearing to the
  target, score so far, contacts, the last event;
* ``tether`` (left, under nav; runs with an umbilical): paid-out length, distance between
  the ends with a slack-to-taut bar, tension at the surface and at the ROV, the winch keys;
* ``banner`` (centre): FAILSAFE and other things the pilot must not miss;
* ``bars`` (bottom left): V1..V4, -5..+5 V (a failed thruster says so);
* ``current`` (bottom right): north-up compass with the ROV's heading and the sea current;
* ``footer`` (bottom centre): the view shown and the keys for help and the menu;
* ``timeline`` (above the footer, replays): the run with its events.

A contact flashes a red frame round the window (:attr:`HudInfo.flash`, fading over
:data:`FLASH_TIME`) with the obstacle in the banner.

Overlays (:class:`Overlay`) cover the window: the F1 help, the Esc menu, the exercise picker,
the briefing before the start and the debrief card at the end.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..runner.common.angles import compass_deg, compass_reading, compass_text, relative_deg

LED_ON = (0, 210, 0)
LED_OFF = (220, 0, 0)
PANEL = (8, 14, 22, 205)
PANEL_EDGE = (90, 110, 130, 255)
TEXT = (240, 242, 245)
DIM = (170, 182, 195)
GOOD = (70, 220, 90)
WARN = (255, 190, 40)
BAD = (255, 70, 60)
SETPOINT = (255, 150, 0)
TARGET = (60, 210, 255)
CURRENT = (90, 170, 255)
V_MAX = 5.0
#: the reference layout is drawn for 1280x720 and scaled by min(w / 1280, h / 720)
REF_W, REF_H = 1280, 720
PANELS = ("status", "tape", "link", "exercise", "banner", "bars", "current", "footer", "timeline", "tether")
FLASH = (255, 40, 30)
FLASH_TIME = 0.8         # s a contact's red frame takes to fade
#: the tether bar turns amber, then red ("TAUT") at these ratios of distance to paid-out length
TETHER_WARN, TETHER_TAUT = 0.9, 0.98


@dataclass
class Overlay:
    """A modal screen: ``kind`` help | menu | picker | briefing | debrief; ``items`` to choose
    from (menu, picker, debrief), ``selected`` index, ``data`` what it shows."""

    kind: str
    items: list = field(default_factory=list)
    selected: int = 0
    data: dict = field(default_factory=dict)
    mode: str = "live"


@dataclass
class HudInfo:
    """Everything the HUD shows besides the vehicle state."""

    state: object = None                 # kaxan.runner.formats.stream.StateMessage or None
    link: str = ""
    link_ok: bool = False
    fps: float | None = None
    rtf: float | None = None
    rejected: int = 0
    labels: list = field(default_factory=list)   # view titles (shown in the footer)
    help: str = ""                       # footer keys
    session: dict | None = None          # the runner's exercise status (formats/control.py)
    seabed: float | None = None          # m, for the altitude when there is no session
    current: tuple | None = None         # (speed, towards [deg]) when there is no session
    overlay: Overlay | None = None
    timeline: dict | None = None         # replays: {start, end, t, events: [(t, kind, text)]}
    notice: str = ""                     # a line for the banner (screenshot saved, ...)
    flash: float = 0.0                   # 0..1: a contact's red frame (1 just touched)
    flash_text: str = ""                 # what was touched, for the banner while it flashes
    sonar_labels: list = field(default_factory=list)   # [(text, (x, y))]: the sonar fan's range rings


def sensor_readings(st):
    """(depth, altitude, (DVL left, right)) texts of the nav panel from the pilot's instruments, when
    the runner's sensor datagram says the HUD shows them (a scenario's ``[sensors] hud = true``);
    None otherwise.  A sensor without a reading says why: FAIL (the instructor's), no lock, range."""
    sensors = getattr(st, "sensors", None) if st is not None else None
    if sensors is None or not sensors.hud:
        return None
    from ..runner.formats.sensors import VALID_BITS
    failed = lambda name: bool(sensors.failed & VALID_BITS[name]) and not sensors.has(name)  # noqa: E731
    depth = (f"DEPTH {sensors.depth:6.2f} m" if sensors.has("depth") else
             "DEPTH  FAIL" if failed("depth") else "DEPTH   ---")
    alt = (f"ALT   {sensors.altitude:6.2f} m" if sensors.has("altimeter") else
           "ALT    FAIL" if failed("altimeter") else "ALT  no echo")
    if sensors.has("dvl"):
        u, v, _ = sensors.dvl
        dvl = (f"DVL fwd {u:+5.2f}", f"stbd {v:+5.2f} m/s")
    else:
        dvl = ("DVL  FAIL" if failed("dvl") else "DVL  no bottom lock", "")
    return depth, alt, dvl


def layout(width: int, height: int) -> dict[str, tuple[int, int, int, int]]:
    """HUD rectangles (x, y, w, h) in pixels from the top left; LED entries are (cx, cy, r, 0)."""
    s = min(width / REF_W, height / REF_H)
    px = lambda v: int(round(v * s))  # noqa: E731
    m = px(10)
    status = (m, m, px(340), px(196))
    tether = (m, status[1] + status[3] + m, px(340), px(100))
    link = (width - m - px(300), m, px(300), px(124))
    tape_w = px(440)
    tape = (width // 2 - tape_w // 2, m, tape_w, px(74))
    exercise = (link[0], link[1] + link[3] + m, px(300), px(286))
    banner_w = px(560)
    banner = (width // 2 - banner_w // 2, tape[1] + tape[3] + m, banner_w, px(46))
    bars = (m, height - m - px(130), px(340), px(130))
    current = (width - m - px(170), height - m - px(170), px(170), px(170))
    x0, x1 = bars[0] + bars[2] + m, current[0] - m
    fw = min(x1 - x0, px(660))
    footer = (x0 + (x1 - x0 - fw) // 2, height - m - px(30), fw, px(30))
    timeline = (footer[0], footer[1] - m - px(46), fw, px(46))
    led_y = status[1] + px(146)
    return {"status": status, "tape": tape, "link": link, "exercise": exercise, "banner": banner,
            "bars": bars, "current": current, "footer": footer, "timeline": timeline, "tether": tether,
            "led_depth": (status[0] + px(18), led_y, px(8), 0),
            "led_heading": (status[0] + px(178), led_y, px(8), 0)}


def _winch_help() -> str:
    from ..runner.controls.keymap import by_action, pretty_key
    out, into = by_action("winch_out"), by_action("winch_in")
    return (f"winch: {'/'.join(pretty_key(k) for k in out.keys)} out, "
            f"{'/'.join(pretty_key(k) for k in into.keys)} in ({out.pad.split(' /')[0]}, {into.pad.split(' /')[0]})")


_WINCH_HELP = _winch_help()


def _deg(a: float) -> float:
    """Angle [rad] in degrees wrapped to (-180, 180] (roll and pitch)."""
    return relative_deg(0.0, a)


def _f(v: float, spec: str) -> str:
    """format(v, spec) that never shows "-0.00", and 3 significant digits for absurd magnitudes."""
    if v is None or not math.isfinite(v):
        return "--"
    if abs(v) >= 1e7:
        return format(v, ".3g")
    text = format(v, spec)
    if float(text) == 0.0:          # -0.004 -> "-0.00": show 0.00 without a sign
        text = format(0.0, spec)
    return text


def _hdg(a: float) -> str:
    return f"{compass_text(a)}°"


def contact_text(contact: dict) -> str:
    """"SEABED 88 N" (or "LEG 207 N", both joined by "+") while the runner's contact status says
    the ROV touches, else ""."""
    parts = []
    for key, name, force in (("seabed", "SEABED", "seabed_force"), ("structure", "LEG", "structure_force")):
        if contact.get(key):
            f = contact.get(force)
            parts.append(f"{name} {f:.0f} N" if isinstance(f, (int, float)) and math.isfinite(f) else name)
    return "+".join(parts)


class Hud:
    """Builds the HUD surface and blends it over a framebuffer."""

    def __init__(self, ctx, size: tuple[int, int]):
        import pygame

        from ..runner.formats.stream import FLAG_DEPTH_HOLD, FLAG_FAILSAFE, FLAG_HEADING_HOLD, FLAG_PAD_CONNECTED
        self._flags = (FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD, FLAG_FAILSAFE, FLAG_PAD_CONNECTED)
        self._pg = pygame
        if not pygame.font.get_init():
            pygame.font.init()
        self.ctx = ctx
        self._prog = ctx.program(
            vertex_shader="""
                #version 330
                in vec2 in_pos;
                out vec2 v_uv;
                void main() { v_uv = in_pos * 0.5 + 0.5; gl_Position = vec4(in_pos, 0.0, 1.0); }""",
            fragment_shader="""
                #version 330
                uniform sampler2D u_hud;
                in vec2 v_uv;
                out vec4 f_color;
                void main() { f_color = texture(u_hud, v_uv); }""")
        self._vbo = ctx.buffer(reserve=64 * 12 * 4, dynamic=True)
        self._vao = ctx.vertex_array(self._prog, [(self._vbo, "2f", "in_pos")])
        self._tex = None
        self.rects = []
        self.text_rects: list = []          # (panel, pygame.Rect) of every text drawn
        self.last_texts: list = []          # (panel, text) of every text drawn
        self.resize(size)

    def resize(self, size: tuple[int, int]) -> None:
        pg = self._pg
        self.size = (int(size[0]), int(size[1]))
        self.s = s = min(self.size[0] / REF_W, self.size[1] / REF_H)
        self._font = pg.font.Font(None, max(12, int(24 * s)))
        self._small = pg.font.Font(None, max(10, int(19 * s)))
        self._big = pg.font.Font(None, max(14, int(30 * s)))
        self._huge = pg.font.Font(None, max(18, int(46 * s)))
        self._surface = pg.Surface(self.size, pg.SRCALPHA, 32)
        if self._tex is not None:
            self._tex.release()
        self._tex = self.ctx.texture(self.size, 4)
        self._quads = 0                     # new size: draw again at once

    def px(self, v: float) -> int:
        return int(round(v * self.s))

    # -- primitives ------------------------------------------------------------------------------
    def _fit(self, text: str, font, width: int) -> str:
        if width <= 0:
            return ""
        if font.size(text)[0] <= width:
            return text
        while text and font.size(text + "…")[0] > width:
            text = text[:-1]
        return text + "…"

    def _text(self, text, pos, color=TEXT, font=None, panel="", width=None, align="left"):
        """Draw text at pos (top left; align right/centre within `width`), cut to `width`."""
        font = font or self._font
        if width is not None:
            text = self._fit(text, font, width)
        if not text:
            return 0
        surf = font.render(text, True, color)
        x, y = pos
        if align == "right" and width is not None:
            x += width - surf.get_width()
        elif align == "center" and width is not None:
            x += (width - surf.get_width()) // 2
        rect = self._surface.blit(surf, (x, y))
        self.text_rects.append((panel, rect))
        self.last_texts.append((panel, text))
        return surf.get_width()

    def _panel(self, rect, fill=PANEL):
        pg = self._pg
        r = pg.Rect(rect)
        pg.draw.rect(self._surface, fill, r, border_radius=self.px(6))
        pg.draw.rect(self._surface, PANEL_EDGE, r, width=1, border_radius=self.px(6))
        self.rects.append(r)
        return r

    def _wrap(self, text: str, font, width: int, lines: int) -> list[str]:
        words, out, line = text.split(), [], ""
        for w in words:
            trial = (line + " " + w).strip()
            if font.size(trial)[0] <= width or not line:
                line = trial
            else:
                out.append(line)
                line = w
            if len(out) == lines:
                break
        if line and len(out) < lines:
            out.append(line)
        if len(out) == lines and " ".join(out) != " ".join(words):
            out[-1] = self._fit(out[-1] + " …", font, width)
        return [self._fit(x, font, width) for x in out]

    # -- the HUD ---------------------------------------------------------------------------------
    def render_surface(self, info: HudInfo):
        """Draw the HUD for `info` into the (transparent) pygame surface and return it."""
        surf = self._surface
        surf.fill((0, 0, 0, 0))
        self.rects, self.text_rects, self.last_texts = [], [], []
        w, h = self.size
        lay = layout(w, h)
        st = info.state
        ses = info.session or {}
        self._nav(lay, st, ses, info)
        self._tape(lay["tape"], st, ses)
        self._link(lay["link"], st, ses, info)
        if ses.get("exercise"):
            self._exercise(lay["exercise"], ses)
        self._banner(lay["banner"], st, ses, info)
        if st is not None and getattr(st, "tether", None) is not None:
            self._tether(lay["tether"], st.tether)
        self._bars(lay["bars"], st, ses)
        self._current(lay["current"], st, ses, info)
        self._footer(lay["footer"], info)
        for text, (lx, ly) in info.sonar_labels:          # the sonar's ring ranges, on the scene
            if self._text(text, (int(lx), int(ly)), DIM, self._small, panel="sonar"):
                self.rects.append(self.text_rects[-1][1])
        if info.flash > 0.0:
            self._flash(info.flash)
        if info.timeline:
            self._timeline(lay["timeline"], info.timeline)
        if info.overlay is not None:
            self._overlay(info.overlay)
        return surf

    def _lines(self, rect, panel):
        x, y, w, _ = rect
        pad = self.px(10)
        return x + pad, y + self.px(7), w - 2 * pad, int(24 * self.s)

    def _nav(self, lay, st, ses, info):
        rect = self._panel(lay["status"])
        x, y, width, line = self._lines(rect, "status")
        half = width // 2
        touching = ""
        if st is not None:
            bias = ses.get("sensor_bias") or {}
            z = st.eta[2] + (bias.get("depth") or 0.0)          # what the depth sensor says
            depth_on = bool(st.flags & self._flags[0])
            heading_on = bool(st.flags & self._flags[1])
            seabed = ses.get("seabed", info.seabed)
            contact = ses.get("contact") or {}
            alt = contact.get("altitude", ses.get("altitude"))
            if alt is None and seabed is not None:
                alt = seabed - (st.eta[2] + 0.25)
            touching = contact_text(contact)
            instruments = sensor_readings(st)
            if instruments is not None:                         # fly by the instruments (module docstring)
                depth_text, alt_text, dvl_text = instruments
            else:
                depth_text = f"DEPTH {_f(z, '6.2f')} m"
                alt_text = f"ALT   {_f(alt, '6.2f')} m" if alt is not None else "ALT     --"
            rows = [(depth_text, f"Z_d {_f(st.depth_ref, '6.2f')} m"),
                    (alt_text, touching or (f"seabed {seabed:g} m" if seabed is not None and instruments is None
                                            else "")),
                    (f"HDG   {_hdg(self._heading(st, ses))}" if self._heading(st, ses) is not None else "HDG   FAIL",
                     f"psi_d {_hdg(st.heading_ref)}" if heading_on else "psi_d  off"),
                    (f"ROLL {_deg(st.eta[3]):+5.1f}°", f"PITCH {_deg(st.eta[4]):+5.1f}°"),
                    dvl_text if instruments is not None else
                    (f"x {_f(st.eta[0], '7.2f')} m", f"y {_f(st.eta[1], '7.2f')} m")]
        else:
            rows = [("DEPTH   --", "Z_d  --"), ("ALT     --", ""), ("HDG   ---", "psi_d ---"),
                    ("ROLL  --", "PITCH  --"), ("x  --", "y  --")]
            depth_on = heading_on = False
        for i, (left, right) in enumerate(rows):
            self._text(left, (x, y + i * line), BAD if i == 1 and touching else TEXT, panel="status",
                       width=half - self.px(4))
            self._text(right, (x + half, y + i * line), (BAD if touching else DIM) if i == 1 else TEXT,
                       panel="status", width=half)
        pg = self._pg
        for key, on, label in (("led_depth", depth_on, "depth hold"), ("led_heading", heading_on, "heading hold")):
            cx, cy, r, _ = lay[key]
            pg.draw.circle(self._surface, LED_ON if on else LED_OFF, (cx, cy), r)
            self._text(label, (cx + r + self.px(6), cy - self.px(8)), panel="status",
                       width=half - 2 * r - self.px(14))
        if st is not None and ses:
            rate = ses.get("yaw_rate", 20)
            mode = f"stick/A-D: turn psi_d {rate:g}°/s" if heading_on else "stick/A-D: thruster 3, ±5 V"
            self._text(mode, (x, rect.bottom - self.px(22)), WARN if not heading_on else DIM, self._small,
                       panel="status", width=width)

    def _tape(self, rect, st, ses):
        pg = self._pg
        r = self._panel(rect)
        surf = self._surface
        cx = r.x + r.w // 2
        span = 120.0                                  # degrees shown across the tape
        k = (r.w - self.px(20)) / span
        top = r.y + self.px(22)
        if st is None or self._heading(st, ses) is None:
            self._text("HEADING ---" if st is None else "HEADING FAIL", (r.x, r.y + self.px(4)), DIM if st is None
                       else BAD, self._small, panel="tape", width=r.w, align="center")
            return
        psi = compass_deg(self._heading(st, ses))
        self._text(f"HDG {compass_reading(psi)}°", (r.x, r.y + self.px(3)), TEXT, self._font, panel="tape", width=r.w,
                   align="center")
        names = {0: "N", 90: "E", 180: "S", 270: "W"}
        first = int(math.floor((psi - span / 2) / 10.0)) * 10
        for d in range(first, first + int(span) + 20, 10):
            off = relative_deg(math.radians(psi), math.radians(d))
            if abs(off) > span / 2:
                continue
            x = int(cx + off * k)
            major = d % 30 == 0
            pg.draw.line(surf, TEXT, (x, top), (x, top + self.px(12 if major else 6)), 1)
            if major:
                label = names.get(d % 360, f"{d % 360:03d}")
                self._text(label, (x - self.px(20), top + self.px(14)), DIM, self._small, panel="tape",
                           width=self.px(40), align="center")
        pg.draw.line(surf, TEXT, (cx, top - self.px(4)), (cx, r.bottom - self.px(4)), 2)
        heading_on = bool(st.flags & self._flags[1])

        def marker(angle_deg, color, shape):
            off = relative_deg(math.radians(psi), math.radians(angle_deg))
            clipped = max(-span / 2, min(span / 2, off))
            x = int(cx + clipped * k)
            yb = r.bottom - self.px(3)
            s = self.px(7)
            if shape == "tri":
                pts = [(x, yb - s * 2), (x - s, yb), (x + s, yb)]
            else:
                pts = [(x, yb - 2 * s), (x - s, yb - s), (x, yb), (x + s, yb - s)]
            pg.draw.polygon(surf, color, pts, 0 if abs(off) <= span / 2 else 2)

        if heading_on:
            marker(compass_deg(st.heading_ref), SETPOINT, "tri")
        ex = ses.get("exercise") or {}
        if ex.get("bearing") is not None:
            marker(ex["bearing"], TARGET, "diamond")

    def _link(self, rect, st, ses, info):
        r = self._panel(rect)
        x, y, width, line = self._lines(r, "link")
        failsafe = bool(ses.get("failsafe")) or (st is not None and bool(st.flags & self._flags[2]))
        if failsafe:
            src, color = "FAILSAFE", BAD
        elif ses.get("input") == "pad" or (not ses and st is not None and st.flags & self._flags[3]):
            src, color = "PAD " + ses.get("pad", ""), GOOD
        elif ses.get("input") == "keyboard":
            src, color = "KEYBOARD", GOOD
        elif ses.get("input"):
            src, color = ses["input"].upper(), DIM
        else:
            src, color = "input: --", DIM
        if failsafe:
            self._pg.draw.rect(self._surface, (120, 0, 0, 230),
                               self._pg.Rect(r.x + 2, y - 2, r.w - 4, int(line * 1.25)))
        self._text(src.strip(), (x, y), TEXT if failsafe else color, self._big, panel="link", width=width)
        self._text(info.link, (x, y + int(1.25 * line)), GOOD if info.link_ok else BAD, self._big,
                   panel="link", width=width)
        t = f"t {_f(st.t, '8.2f')} s" if st is not None else "t  --"
        rtf = "RTF --" if info.rtf is None else f"RTF {_f(info.rtf, '4.2f')}"
        fps = "fps --" if info.fps is None else f"fps {info.fps:4.0f}"
        self._text(f"{t}   {rtf}   {fps}", (x, y + int(2.5 * line)), TEXT, self._small, panel="link", width=width)
        state = ses.get("state")
        extra = {"paused": ("PAUSED", WARN), "passed": ("PASSED", GOOD), "failed": ("FAILED", BAD)}.get(state)
        if extra is None and state == "running":
            extra = ("RUNNING", GOOD)
        if info.rejected:
            self._text(f"rejected {info.rejected}", (x + width // 2, y + int(3.4 * line)), DIM, self._small,
                       panel="link", width=width // 2, align="right")
        if extra:
            self._text(extra[0], (x, y + int(3.4 * line)), extra[1], self._font, panel="link", width=width // 2)

    def _exercise(self, rect, ses):
        ex = ses["exercise"]
        r = self._panel(rect)
        x, y, width, line = self._lines(r, "exercise")
        self._text(ses.get("name", "exercise"), (x, y), TEXT, self._font, panel="exercise", width=width - self.px(40))
        self._text(ex.get("step", ""), (x, y), DIM, self._small, panel="exercise", width=width, align="right")
        y += line
        t, limit = ex.get("t", 0.0), ex.get("time_limit") or 0.0
        left = max(0.0, limit - t)
        color = BAD if left < 15 else TEXT
        self._text(f"TIME {t:5.1f} s   {left:5.1f} s left", (x, y), color, panel="exercise", width=width)
        y += line
        bar = self._pg.Rect(x, y, width, self.px(6))
        self._pg.draw.rect(self._surface, (60, 70, 80, 255), bar)
        if limit > 0:
            self._pg.draw.rect(self._surface, color + (255,), self._pg.Rect(x, y, int(width * min(1.0, t / limit)), bar.h))
        y += self.px(12)
        state = ex.get("state", "running")
        if state != "running":
            big = "PASSED" if state == "passed" else "FAILED"
            self._text(big, (x, y), GOOD if state == "passed" else BAD, self._big, panel="exercise", width=width)
            y += int(line * 1.3)
            for text in self._wrap(ex.get("reason", ""), self._small, width, 2):
                self._text(text, (x, y), DIM, self._small, panel="exercise", width=width)
                y += int(line * 0.8)
            return
        for text in self._wrap(ex.get("objective", ""), self._font, width, 2):
            self._text(text, (x, y), WARN, panel="exercise", width=width)
            y += line
        self._text(ex.get("progress", ""), (x, y), TEXT, self._small, panel="exercise", width=width)
        y += int(line * 0.9)
        if ex.get("distance") is not None:
            rel = ""
            if self._psi is not None:
                d = relative_deg(math.radians(self._psi), math.radians(ex["bearing"]))
                rel = f" ({'R' if d >= 0 else 'L'} {abs(d):.0f}°)"
            self._text(f"TARGET {ex['distance']:5.1f} m  brg {compass_reading(ex['bearing'])}°{rel}", (x, y), TARGET,
                       panel="exercise", width=width)
            y += line
        if ex.get("depth_to_go") is not None:
            dz = ex["depth_to_go"]
            self._text(f"depth to go {dz:+5.2f} m ({'down' if dz > 0 else 'up'})", (x, y), TARGET, self._small,
                       panel="exercise", width=width)
            y += int(line * 0.85)
        est = ex.get("score_estimate")
        score = f"score so far {est[0]:.0f}/{est[1]:.0f}" if est else "score  --"
        self._text(score, (x, y), TEXT, self._small, panel="exercise", width=width // 2 + self.px(40))
        self._text(f"contacts {ex.get('contacts', 0)}", (x, y), BAD if ex.get("contacts") else DIM, self._small,
                   panel="exercise", width=width, align="right")
        y += int(line * 0.85)
        events = [e for e in ses.get("events", []) if e[1] not in ("start",)]
        if events:
            t_e, kind, text = events[-1]
            self._text(f"{t_e:5.1f} s {kind}: {text}", (x, y), DIM, self._small, panel="exercise", width=width)

    @staticmethod
    def _heading(st, ses) -> float | None:
        """The heading the compass says [rad]: the true one plus an instructor's sensor bias, or
        the heading sensor's reading when the HUD flies by the instruments (None: it gives none)."""
        sensors = getattr(st, "sensors", None)
        if sensors is not None and sensors.hud:
            return sensors.heading if sensors.has("heading") else None
        return st.eta[5] + ((ses.get("sensor_bias") or {}).get("heading") or 0.0)

    def _flash(self, strength: float) -> None:
        """A red frame round the window, ``strength`` 0..1 (a contact just happened)."""
        pg = self._pg
        w, h = self.size
        b = max(4, self.px(14))
        color = FLASH + (int(230 * min(1.0, strength)),)
        for r in (pg.Rect(0, 0, w, b), pg.Rect(0, h - b, w, b), pg.Rect(0, b, b, h - 2 * b),
                  pg.Rect(w - b, b, b, h - 2 * b)):
            pg.draw.rect(self._surface, color, r)
            self.rects.append(r)

    def _tether(self, rect, tether):
        pg = self._pg
        r = self._panel(rect)
        x, y, width, line = self._lines(r, "tether")
        ratio = tether.distance / tether.paid_out if tether.paid_out > 0 else 0.0
        color = BAD if ratio >= TETHER_TAUT else (WARN if ratio >= TETHER_WARN else GOOD)
        self._text(f"TETHER {_f(tether.paid_out, '5.1f')} m out", (x, y), TEXT, panel="tether",
                   width=width // 2 + self.px(30))
        self._text("TAUT" if ratio >= TETHER_TAUT else f"{_f(tether.distance, '5.1f')} m apart", (x, y),
                   color, panel="tether", width=width, align="right")
        y += line
        bar = pg.Rect(x, y + self.px(2), width, self.px(8))
        pg.draw.rect(self._surface, (60, 70, 80, 255), bar)
        pg.draw.rect(self._surface, color + (255,), pg.Rect(bar.x, bar.y, int(bar.w * min(1.0, max(0.0, ratio))), bar.h))
        y += self.px(16)
        self._text(f"tension {_f(tether.tension_top, '6.0f')} N top  {_f(tether.tension_rov, '6.0f')} N ROV",
                   (x, y), TEXT, self._font, panel="tether", width=width)
        y += line
        self._text(_WINCH_HELP, (x, y), DIM, self._small, panel="tether", width=width)

    def _banner(self, rect, st, ses, info):
        failsafe = bool(ses.get("failsafe")) or (st is not None and bool(st.flags & self._flags[2]))
        text, color = "", TEXT
        if info.flash > 0.0 and info.flash_text and not failsafe:
            text, color = f"CONTACT: {info.flash_text}", BAD
        elif failsafe:
            why = ses.get("failsafe_reason") or "pad unplugged"
            text, color = f"FAILSAFE: {why}. Plug the pad in, or press Enter to drive by keyboard", BAD
        elif ses.get("message"):
            text, color = ses["message"], WARN
        elif info.notice:
            text, color = info.notice, TEXT
        elif ses.get("state") == "paused" and info.overlay is None:
            text, color = "PAUSED: P to resume", WARN
        if not text:
            return
        r = self._panel(rect, (90, 0, 0, 225) if failsafe else PANEL)
        lines = self._wrap(text, self._font, r.w - self.px(16), 2)
        y = r.y + (r.h - len(lines) * int(20 * self.s)) // 2
        for line in lines:
            self._text(line, (r.x + self.px(8), y), TEXT if failsafe else color, panel="banner",
                       width=r.w - self.px(16), align="center")
            y += int(20 * self.s)

    def _bars(self, rect, st, ses):
        pg = self._pg
        r = self._panel(rect)
        s = self.s
        bx, by, bw, bh = r.x, r.y, r.w, r.h
        row_h = (bh - int(10 * s)) // 4
        bar_x, bar_w = bx + int(40 * s), bw - int(130 * s)
        volts = st.voltages if st is not None else (0.0,) * 4
        failed = set(ses.get("thruster_failed", []))
        labels = {int(k): v for k, v in (ses.get("thruster_faults") or {}).items() if str(k).isdigit()}
        for i, v in enumerate(volts):
            ry = by + int(5 * s) + i * row_h
            self._text(f"V{i + 1}", (bx + int(8 * s), ry + int(4 * s)), panel="bars", width=int(30 * s))
            bar = pg.Rect(bar_x, ry + int(4 * s), bar_w, row_h - int(10 * s))
            pg.draw.rect(self._surface, (60, 60, 70, 230), bar)
            frac = max(-1.0, min(1.0, v / V_MAX))
            mid = bar.x + bar.w // 2
            fill = int(round(frac * bar.w / 2))
            color = (255, 150, 0) if frac >= 0 else (0, 190, 255)
            pg.draw.rect(self._surface, color + (255,), pg.Rect(min(mid, mid + fill), bar.y, abs(fill), bar.h))
            pg.draw.line(self._surface, TEXT, (mid, bar.y), (mid, bar.bottom - 1))
            label = labels.get(i + 1) or ("FAILED" if i + 1 in failed else f"{_f(v, '+5.2f')} V")
            bad = i + 1 in failed or i + 1 in labels
            self._text(label, (bar.right + int(8 * s), ry + int(4 * s)), BAD if bad else TEXT,
                       panel="bars", width=bx + bw - bar.right - int(12 * s))

    def _current(self, rect, st, ses, info):
        pg = self._pg
        r = self._panel(rect)
        surf = self._surface
        cx, cy = r.x + r.w // 2, r.y + r.h // 2 - self.px(8)
        rad = min(r.w, r.h) // 2 - self.px(26)
        pg.draw.circle(surf, (120, 135, 150, 255), (cx, cy), rad, 1)
        self._text("N", (cx - self.px(10), cy - rad - self.px(18)), DIM, self._small, panel="current",
                   width=self.px(20), align="center")

        def arrow(angle_deg, length, color, width):
            a = math.radians(angle_deg)
            dx, dy = math.sin(a), -math.cos(a)          # north up, east right
            tip = (cx + dx * length, cy + dy * length)
            tail = (cx - dx * length * 0.6, cy - dy * length * 0.6)
            pg.draw.line(surf, color, tail, tip, width)
            nx, ny = -dy, dx
            head = self.px(8)
            pg.draw.polygon(surf, color, [tip, (tip[0] - dx * head + nx * head * 0.6, tip[1] - dy * head + ny * head * 0.6),
                                          (tip[0] - dx * head - nx * head * 0.6, tip[1] - dy * head - ny * head * 0.6)])

        if st is not None:
            heading = self._heading(st, ses) if sensor_readings(st) is not None else st.eta[5]
            if heading is not None:
                arrow(compass_deg(heading), rad * 0.55, (255, 215, 0), max(2, self.px(4)))
        cur = ses.get("current")
        speed, towards = (cur["speed"], cur["towards"]) if cur else (info.current or (None, None))
        if speed is not None and speed > 0:
            arrow(towards, rad * 0.95, CURRENT, max(2, self.px(3)))
            text = f"current {speed:.2f} m/s {compass_reading(towards)}°"
        elif speed is not None:
            text = "no current"
        else:
            text = "current --"
        self._text(text, (r.x + self.px(4), r.bottom - self.px(22)), CURRENT, self._small, panel="current",
                   width=r.w - self.px(8), align="center")

    def _footer(self, rect, info):
        r = self._panel(rect)
        view = " | ".join(info.labels)
        text = (view + "    " if view else "") + (info.help or "F1 help   Esc menu")
        self._text(text, (r.x + self.px(8), r.y + (r.h - int(19 * self.s)) // 2 + self.px(2)), TEXT, self._small,
                   panel="footer", width=r.w - self.px(16), align="center")

    def _timeline(self, rect, tl):
        from ..runner.formats.telemetry import EVENT_COLORS
        pg = self._pg
        r = self._panel(rect)
        x0, x1 = r.x + self.px(10), r.right - self.px(10)
        y = r.y + self.px(14)
        pg.draw.line(self._surface, DIM, (x0, y), (x1, y), 2)
        span = max(tl["end"] - tl["start"], 1e-9)

        def pos(t: float) -> int:     # a time on the bar; outside the run (or not a number): its ends
            f = (t - tl["start"]) / span if math.isfinite(t) else 0.0
            return int(x0 + (x1 - x0) * min(max(f, 0.0), 1.0))
        near = None
        for t, kind, text in tl.get("events", []):
            if kind == "start":
                continue
            hexcol = EVENT_COLORS.get(kind, "#aaaaaa")
            color = tuple(int(hexcol[i:i + 2], 16) for i in (1, 3, 5))
            pg.draw.line(self._surface, color, (pos(t), y - self.px(8)), (pos(t), y + self.px(8)), 3)
            if t <= tl["t"] + 1e-6:
                near = (t, kind, text)
        xc = pos(tl["t"])
        pg.draw.polygon(self._surface, TEXT, [(xc, y + self.px(3)), (xc - self.px(6), y + self.px(13)),
                                              (xc + self.px(6), y + self.px(13))])
        label = f"{tl['t'] - tl['start']:.1f} / {span:.1f} s"
        if near is not None:
            label += f"   last: {near[0]:.1f} s {near[1]}: {near[2]}"
        self._text(label, (x0, r.bottom - self.px(20)), TEXT, self._small, panel="timeline", width=x1 - x0)

    # -- overlays --------------------------------------------------------------------------------
    def _overlay(self, ov: Overlay):
        pg = self._pg
        w, h = self.size
        full = pg.Rect(0, 0, w, h)
        dim = pg.Surface((w, h), pg.SRCALPHA, 32)
        dim.fill((0, 0, 0, 150))
        self._surface.blit(dim, (0, 0))
        self.rects.append(full)
        getattr(self, f"_ov_{ov.kind}")(ov)

    def _box(self, bw, bh):
        w, h = self.size
        bw, bh = min(bw, w - self.px(20)), min(bh, h - self.px(20))
        return self._panel(((w - bw) // 2, (h - bh) // 2, bw, bh), (10, 18, 28, 240))

    def _items(self, ov, x, y, width, panel):
        line = int(34 * self.s)
        for i, item in enumerate(ov.items):
            sel = i == ov.selected
            if sel:
                self._pg.draw.rect(self._surface, (40, 90, 140, 255), self._pg.Rect(x - self.px(6), y - self.px(4),
                                                                                   width + self.px(12), line))
            self._text(("> " if sel else "   ") + item, (x, y), TEXT if sel else DIM, self._big, panel=panel,
                       width=width)
            y += line
        return y

    def _ov_menu(self, ov):
        r = self._box(self.px(440), self.px(90) + int(34 * self.s) * len(ov.items) + self.px(40))
        x, y = r.x + self.px(24), r.y + self.px(16)
        self._text(ov.data.get("title", "PAUSED"), (x, y), WARN, self._huge, panel="overlay", width=r.w - self.px(48))
        y = self._items(ov, x, y + self.px(58), r.w - self.px(48), "overlay")
        self._text("Up/Down (d-pad)  Enter (A) choose   Esc (B) resume", (x, r.bottom - self.px(26)), DIM, self._small,
                   panel="overlay", width=r.w - self.px(48))

    def _ov_help(self, ov):
        from ..runner.controls.keymap import MOUSE_HELP, help_rows
        rows = help_rows(ov.mode)
        w, h = self.size
        r = self._box(w - self.px(40), h - self.px(40))
        x0, y0 = r.x + self.px(20), r.y + self.px(14)
        self._text("KEYS AND PAD  (F1 or Back closes)", (x0, y0), WARN, self._big, panel="overlay",
                   width=r.w - self.px(40))
        groups: dict[str, list] = {}
        for group, keys, pad, label in rows:
            groups.setdefault(group, []).append((keys, pad, label))
        entries = []
        for group, items in groups.items():
            entries.append(("head", group, "", ""))
            entries += [("row", *it) for it in items]
        if ov.mode == "live":
            entries.append(("head", "Mouse", "", ""))
            entries += [("row", a, "", b) for a, b in MOUSE_HELP]
        col_w = (r.w - self.px(60)) // 2
        avail = r.bottom - (y0 + self.px(40)) - self.px(10)
        per_col = (len(entries) + 1) // 2
        line = max(10, min(int(24 * self.s), avail // max(per_col, 1)))
        font = self._pg.font.Font(None, max(10, int(line * 0.9)))
        for i, (kind, a, b, c) in enumerate(entries):
            col, row = divmod(i, per_col)
            x = x0 + col * (col_w + self.px(20))
            y = y0 + self.px(40) + row * line
            if kind == "head":
                self._text(a.upper(), (x, y), WARN, font, panel="overlay", width=col_w)
                continue
            kw = int(col_w * 0.2)
            pw = int(col_w * 0.21)
            self._text(a, (x, y), TEXT, font, panel="overlay", width=kw - self.px(6))
            self._text(b, (x + kw, y), TARGET, font, panel="overlay", width=pw - self.px(6))
            self._text(c, (x + kw + pw, y), DIM, font, panel="overlay", width=col_w - kw - pw)

    def _ov_picker(self, ov):
        w, h = self.size
        r = self._box(w - self.px(60), h - self.px(60))
        x0, y0 = r.x + self.px(24), r.y + self.px(16)
        self._text("KAXAN ROV TRAINING: choose an exercise", (x0, y0), WARN, self._big, panel="overlay",
                   width=r.w - self.px(48))
        left_w = int(r.w * 0.38)
        entries = ov.data.get("entries", [])
        line = int(30 * self.s)
        y = y0 + self.px(48)
        for i, e in enumerate(entries):
            sel = i == ov.selected
            if sel:
                self._pg.draw.rect(self._surface, (40, 90, 140, 255),
                                   self._pg.Rect(x0 - self.px(6), y - self.px(3), left_w, line))
            limit = f"  {e['time_limit']:.0f} s" if e.get("time_limit") else ""
            self._text(f"{i + 1}. {e['name']}{limit}", (x0, y), TEXT if sel else DIM, self._font, panel="overlay",
                       width=left_w - self.px(12))
            y += line
        if entries:
            e = entries[ov.selected]
            bx, bw = x0 + left_w + self.px(20), r.right - self.px(24) - (x0 + left_w + self.px(20))
            by = y0 + self.px(48)
            self._text(e["name"], (bx, by), TEXT, self._big, panel="overlay", width=bw)
            by += int(40 * self.s)
            n = max(3, (r.bottom - by - self.px(120)) // int(22 * self.s))
            for text in self._wrap(e.get("briefing", ""), self._font, bw, n):
                self._text(text, (bx, by), TEXT, self._font, panel="overlay", width=bw)
                by += int(22 * self.s)
            by += self.px(8)
            for label in e.get("objectives", []):
                self._text("• " + label, (bx, by), WARN, self._font, panel="overlay", width=bw)
                by += int(22 * self.s)
        if ov.data.get("error"):
            self._text(ov.data["error"], (x0, r.bottom - self.px(52)), BAD, self._small, panel="overlay",
                       width=r.w - self.px(48))
        self._text("Up/Down choose   Enter (A) start   F1 keys   Esc (B) quit", (x0, r.bottom - self.px(28)), DIM,
                   self._small, panel="overlay", width=r.w - self.px(48))

    def _ov_briefing(self, ov):
        w, h = self.size
        r = self._box(min(w - self.px(60), self.px(900)), min(h - self.px(60), self.px(520)))
        x0, y0, bw = r.x + self.px(24), r.y + self.px(16), r.w - self.px(48)
        d = ov.data
        self._text(d.get("name", ""), (x0, y0), WARN, self._big, panel="overlay", width=bw)
        y = y0 + int(44 * self.s)
        n = max(3, (r.bottom - y - self.px(110)) // int(22 * self.s))
        for text in self._wrap(d.get("briefing", ""), self._font, bw, n):
            self._text(text, (x0, y), TEXT, self._font, panel="overlay", width=bw)
            y += int(22 * self.s)
        y += self.px(8)
        for label in d.get("objectives", []):
            self._text("• " + label, (x0, y), WARN, self._font, panel="overlay", width=bw)
            y += int(22 * self.s)
        self._text("Enter / P / A: start      F1: keys      Esc: menu", (x0, r.bottom - self.px(30)), GOOD, self._font,
                   panel="overlay", width=bw)

    def _ov_debrief(self, ov):
        w, h = self.size
        r = self._box(min(w - self.px(60), self.px(980)), h - self.px(60))
        x0, y0, bw = r.x + self.px(24), r.y + self.px(14), r.w - self.px(48)
        c = ov.data.get("card", {})
        color = {"PASS": GOOD, "FAIL": BAD}.get(c.get("result"), WARN)
        self._text(f"{c.get('name', '')}: {c.get('result', '')}", (x0, y0), color, self._huge, panel="overlay", width=bw)
        y = y0 + int(52 * self.s)
        self._text(c.get("reason", ""), (x0, y), TEXT, self._font, panel="overlay", width=bw)
        y += int(28 * self.s)
        if c.get("score"):
            note = "" if c.get("counted") else "  (not counted: not passed)"
            self._text(f"SCORE {c['score']}{note}", (x0, y), TEXT, self._big, panel="overlay", width=bw)
            y += int(36 * self.s)
            for name, value, pts, mx in c.get("terms", []):
                self._text(name, (x0, y), DIM, self._font, panel="overlay", width=int(bw * 0.5))
                self._text(value, (x0 + int(bw * 0.5), y), TEXT, self._font, panel="overlay", width=int(bw * 0.25))
                self._text(f"{pts:.1f} / {mx:.0f}", (x0 + int(bw * 0.75), y), TEXT, self._font, panel="overlay",
                           width=int(bw * 0.25), align="right")
                y += int(24 * self.s)
        y += self.px(6)
        items_top = r.bottom - self.px(40) - int(34 * self.s) * len(ov.items)
        for t, kind, text in c.get("events", []):
            if y + int(20 * self.s) > items_top - self.px(30):
                break
            self._text(f"{t:7.1f} s  {kind}: {text}", (x0, y), DIM, self._small, panel="overlay", width=bw)
            y += int(20 * self.s)
        if c.get("files"):
            self._text("card: " + c["files"][-1], (x0, items_top - self.px(26)), DIM, self._small, panel="overlay",
                       width=bw)
        self._items(ov, x0, items_top, bw, "overlay")

    # -- upload --------------------------------------------------------------------------------
    _psi = None

    #: seconds between two renders of the HUD surface; 0 = every frame (screenshots).  The
    #: window sets 1/20 s: the texture is still blended over every frame, and a pilot reads
    #: numbers no faster (drawing and uploading it costs a software rasterizer ~10 ms).
    min_interval = 0.0
    _last_refresh = -1e9
    _quads = 0

    def draw(self, fbo, info: HudInfo) -> None:
        """Render the HUD and blend it over `fbo`; only the drawn rectangles are uploaded and blended."""
        import time

        import moderngl
        now = time.monotonic()
        if self.min_interval <= 0 or now - self._last_refresh >= self.min_interval or not self._quads:
            self._last_refresh = now
            self._refresh(info)
        if not self._quads:
            return
        fbo.use()
        fbo.viewport = (0, 0) + self.size
        self.ctx.enable(moderngl.BLEND)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._tex.use(0)
        self._prog["u_hud"].value = 0
        self._vao.render(vertices=self._quads)
        self.ctx.disable(moderngl.BLEND)

    def _refresh(self, info: HudInfo) -> None:
        """Draw the surface and upload the rectangles drawn to the texture."""
        self._psi = compass_deg(info.state.eta[5]) if info.state is not None else None
        surf = self.render_surface(info)
        w, h = self.size
        screen = self._pg.Rect(0, 0, w, h)
        quads = []
        rects = [r for r in self.rects]
        if any(r.w >= w and r.h >= h for r in rects):
            rects = [screen]
        for rect in rects:
            r = rect.clip(screen)
            if r.w <= 0 or r.h <= 0:
                continue
            gl_y = h - r.bottom   # GL rows count from the bottom
            self._tex.write(self._pg.image.tobytes(surf.subsurface(r), "RGBA", True),
                            viewport=(r.x, gl_y, r.w, r.h))
            x0, x1 = 2 * r.x / w - 1, 2 * r.right / w - 1
            y0, y1 = 2 * gl_y / h - 1, 2 * (gl_y + r.h) / h - 1
            quads += [x0, y0, x1, y0, x1, y1, x0, y0, x1, y1, x0, y1]
        self._quads = len(quads) // 2
        if not quads:
            return
        data = np.array(quads, dtype="f4").tobytes()
        if self._vbo.size < len(data):
            self._vbo.orphan(len(data) * 2)
        self._vbo.write(data)
