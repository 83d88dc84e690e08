"""The viewer window: pygame + moderngl, rendering at the display rate.

Usage::

    source = LiveSource.listen("127.0.0.1", 47800)      # or ReplaySource(...), DemoSource()
    App(source, size=(1280, 720)).run()

The loop follows the split of pygame's examples: ``_process_events()``
(keys, mouse, window), ``_update()`` (drain the stream, interpolate the state
for this frame's time, local camera controls), ``_draw()`` (views + HUD),
then ``pygame.display.flip()`` (vsync where the driver offers it).  Frames
are not tied to the stream: the state is interpolated for every frame.

Keys: the one key map of :mod:`kaxan.runner.controls.keymap` (F1 shows it): V/Tab or 1 2 3
the view, Q/E and T/G the orbit camera (90 deg/s, 3 m/s as App. C.2's joystick), mouse drag
the same, wheel zoom, C reset the camera (the runner's camera-reset flag does too), F2 the
HUD, F12 a screenshot, Esc the menu (resume / quit; with the runner also restart and the
exercise list); replay: Space or P pause, + / - speed, , / . seek -5 / +5 s, N / B next /
previous event, Home restart.

With ``link`` (a :class:`kaxan.viewer.trainee.TraineeLink`, ``--control``) the window is
the trainee's application: the pad and the flight keys are read here and sent to the runner,
which steps the FMU; P pauses the simulation, Esc pauses and opens the menu, the exercise
picker, the briefing and the debrief card are shown here.  The runner's status also brings the
contacts (a red flash round the window when the ROV touches, a mark where it touched) and an
instructor's fog.  Closing the window ends the run.
Ctrl-C and SIGTERM close like the window's close button and :meth:`App.run` returns 130 or 143.
"""
from __future__ import annotations

import math
import sys
import time

from ..runner.common.errors import interrupt_status
from ..runner.controls import keymap
from ..runner.formats.stream import StateMessage

from .hud import HudInfo, Overlay
from .render import MODES, ViewSettings
from .scene import SceneConfig

#: where F12 writes its PNGs unless told otherwise: the folder `kaxan run` records runs in
SCREENSHOT_DIR = "runs"
HELP = "F1 help   Esc menu   V view"
LIVE_HELP = "F1 help   Esc menu   P pause   V view"
REPLAY_HELP = "F1 help   Space pause   +/- speed   ,/. seek   N/B events   Esc menu"
#: window actions of the key map that this class handles itself
WINDOW_ACTIONS = ("help", "toggle_hud", "screenshot", "next_view", "view_orbit", "view_front", "view_split",
                  "pause", "menu", "replay_pause", "faster", "slower", "seek+", "seek-", "next_event",
                  "previous_event", "replay_start", "reset_camera")


class DemoSource:
    """A scripted run (the bench's orbit, looped) for trying the viewer without the runner."""

    def __init__(self, period_frames: int = 1800, rate: float = 50.0):
        self.n = period_frames
        self.rate = rate
        self.start: float | None = None
        self.rejected = 0
        self.camera_resets = 0

    def update(self, now: float) -> int:
        if self.start is None:
            self.start = now
        return 0

    def state(self, now: float) -> StateMessage:
        from .bench import scripted_state
        k = (now - (self.start or now)) * 60.0
        a = scripted_state(int(k) % self.n, self.n)
        b = scripted_state((int(k) + 1) % self.n, self.n)
        from .live import interpolate
        msg = interpolate(a, b, k - int(k))
        msg.camera_angle, msg.t = 45.0, now - (self.start or now)
        return msg

    def link_ok(self, now: float) -> bool:
        return True

    def real_time_factor(self) -> float:
        return 1.0

    def label(self) -> str:
        return "DEMO"


class WindowOpenError(RuntimeError):
    """The window or its OpenGL 3.3 context could not be created: the machine's part, not the
    viewer's (an error once the window is open is not this)."""


class App:
    """Window, loop and controls around a state source."""

    def __init__(self, source, size=(1280, 720), config: SceneConfig | None = None,
                 settings: ViewSettings | None = None, fullscreen: bool = False, vsync: bool = True,
                 fps_cap: float = 0.0, title: str = "KAXAN ROV viewer", render_scale: float | None = None,
                 link=None, screenshot_dir=SCREENSHOT_DIR):
        self.source = source
        self.screenshot_dir = screenshot_dir  # where F12 writes (the runs' folder, not the cwd's root)
        self.link = link                      # TraineeLink: the window is the trainee's application
        self.mode = keymap.REPLAY if hasattr(source, "toggle_pause") else keymap.LIVE
        self.overlay: Overlay | None = None
        self.notice = ""
        self._notice_until = 0.0
        self._menu_axis = 0.0
        self._briefed: object = None
        self._marks_seen: set = set()
        self._flash_at = -1e9
        self._flash_text = ""
        if link is not None:
            self.title = "KAXAN ROV trainer"
        self.size = (int(size[0]), int(size[1]))
        self.config = config or SceneConfig()
        self.settings = settings or ViewSettings()
        self.fullscreen = fullscreen
        self.vsync = vsync
        self.fps_cap = fps_cap
        self.title = title if link is None else "KAXAN ROV trainer"
        self.render_scale = render_scale     # None: auto (0.5 on a software rasterizer, else 1)
        self.running = False
        self.renderer = "?"
        self.show_hud = True
        self.frames = 0
        self.fps: float | None = None
        self.measured_fps = 0.0
        self._dt_avg: float | None = None
        self._resets_seen = getattr(source, "camera_resets", 0)
        self._drag: tuple[int, int] | None = None

    # -- setup ---------------------------------------------------------------------------
    def _open_window(self):
        import moderngl
        import pygame

        from .offscreen import signals_to_main_thread
        with signals_to_main_thread():
            try:
                self._create_window_and_context()
            except (pygame.error, moderngl.Error) as exc:     # no display, no OpenGL 3.3 there
                raise WindowOpenError(f"cannot open the viewer window: {exc}") from None

    def _create_window_and_context(self):
        import moderngl
        import pygame

        pygame.display.init()
        pygame.font.init()
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_FORWARD_COMPATIBLE_FLAG, 1)
        flags = pygame.OPENGL | pygame.DOUBLEBUF | pygame.RESIZABLE
        if self.fullscreen:
            flags |= pygame.FULLSCREEN
        import warnings
        try:
            with warnings.catch_warnings():  # "regular vsync not available": not an error
                warnings.simplefilter("ignore")
                pygame.display.set_mode(self.size, flags, vsync=1 if self.vsync else 0)
        except pygame.error:  # no vsync on this driver
            pygame.display.set_mode(self.size, flags)
        pygame.display.set_caption(self.title)
        self.size = pygame.display.get_window_size()
        self.ctx = moderngl.create_context(require=330)
        self.renderer = str(self.ctx.info.get("GL_RENDERER", "?"))
        from .render import FrameRenderer
        if self.render_scale is None:
            big = self.size[0] * self.size[1] > 640 * 360
            self.render_scale = SOFTWARE_RENDER_SCALE if big and is_software(self.ctx) else 1.0
        self.frame = FrameRenderer(self.ctx, self.size, self.config, self.render_scale)
        self.frame.hud.min_interval = HUD_INTERVAL
        self._pg = pygame
        self._keys = keymap.key_codes(self.mode)
        codes = {}
        for code, action in self._keys.items():
            codes.setdefault(action, []).append(code)
        self._codes = codes
        self._menu_keys = {name: [pygame.key.key_code(k) for k in keys] for name, keys in keymap.MENU_KEYS.items()}
        if self.link is not None:
            self.link.open_pads()

    # -- loop ------------------------------------------------------------------------------
    def run(self, duration: float | None = None, frames: int | None = None, save_on_exit=None) -> int:
        """Run until closed (or `duration` s / `frames` frames); returns an exit status.

        0 when closed (window, Esc/Q, duration/frames), 130 on Ctrl-C and 143 on SIGTERM
        (:func:`kaxan.runner.common.errors.interrupt_status`); either way the window,
        the GL context and the source are closed.  `save_on_exit`: PNG path for the last
        frame shown.
        """
        status = 0
        t_start = t_first = time.monotonic()
        frames_first = 0
        try:
            self._open_window()
            pg = self._pg
            self.running = True
            t_start = last = t_first = time.monotonic()
            clock = pg.time.Clock()
            while self.running:
                now = time.monotonic()
                dt, last = now - last, now
                self._process_events()
                if self.link is not None:
                    self._serve_link(now)
                self._update(now, dt)
                self._draw(now)
                if save_on_exit is not None and (not self.running or (duration is not None and now - t_start >= duration)
                                                 or (frames is not None and self.frames + 1 >= frames)):
                    self.save_screenshot(save_on_exit)
                pg.display.flip()
                self.frames += 1
                if self.link is not None:
                    self.link.ready()            # the first frame of this scene is on screen
                if self.frames == 1:          # the first frame pays for shaders and textures
                    t_first, frames_first = now, 1
                elif dt > 0:
                    self._dt_avg = dt if self._dt_avg is None else 0.9 * self._dt_avg + 0.1 * dt
                    self.fps = 1.0 / self._dt_avg
                if self.fps_cap > 0:
                    clock.tick(self.fps_cap)
                if duration is not None and now - t_start >= duration:
                    break
                if frames is not None and self.frames >= frames:
                    break
        except KeyboardInterrupt as exc:      # Ctrl-C / SIGTERM: close as Esc does, no traceback
            status = interrupt_status(exc)
        finally:
            self.running = False
            end = time.monotonic()
            if self.frames > 2:
                self.measured_fps = (self.frames - frames_first) / max(end - t_first, 1e-9)
            else:
                self.measured_fps = self.frames / max(end - t_start, 1e-9)
            self.close()
        return status

    def close(self) -> None:
        """Close the source, release the GL context and close the window (safe to call twice)."""
        import sys
        if self.link is not None:
            self.link.close()
        close = getattr(self.source, "close", None)
        if close:
            close()
        ctx, self.ctx = getattr(self, "ctx", None), None
        if ctx is not None:
            ctx.release()
        display = getattr(sys.modules.get("pygame"), "display", None)  # None: interrupted while importing
        if display is not None and display.get_init():
            display.quit()

    def _process_events(self) -> None:
        pg = self._pg
        s = self.settings
        for ev in pg.event.get():
            if ev.type == pg.QUIT:
                self.quit()
                continue
            if ev.type == pg.VIDEORESIZE or ev.type == getattr(pg, "WINDOWSIZECHANGED", -1):
                self.size = pg.display.get_window_size()
                self.frame.resize(self.size)
                continue
            if ev.type == pg.KEYDOWN and self._keys.get(ev.key) == "screenshot":
                self.act("screenshot")        # in every screen: the picker, a briefing, a menu too
                continue
            modal = self.overlay is not None and self.overlay.kind != "help"
            if self.link is not None:
                for action in self.link.handle(ev, modal):
                    self.act(action)
            if modal:
                self._menu_event(ev)
                continue
            if ev.type == pg.KEYDOWN:
                action = self._keys.get(ev.key)
                if action is None:
                    continue
                if self.link is not None and (action in keymap.KEY_AXES or action in _PAD_KEY_ACTIONS):
                    continue                  # the pad/keyboard reader has it (flight, camera)
                self.act(action)
            elif ev.type == pg.JOYBUTTONDOWN and self.link is None:
                pass                          # a plain viewer reads no pad
            elif ev.type == pg.MOUSEBUTTONDOWN and ev.button == 1:
                self._drag = ev.pos
            elif ev.type == pg.MOUSEBUTTONUP and ev.button == 1:
                self._drag = None
            elif ev.type == pg.MOUSEMOTION and self._drag is not None:
                dx, dy = ev.pos[0] - self._drag[0], ev.pos[1] - self._drag[1]
                self._drag = ev.pos
                s.angle_offset += 0.3 * dx
                s.height_offset += 0.02 * dy
            elif ev.type == pg.MOUSEWHEEL:
                s.zoom = min(max(s.zoom * (1.1 ** ev.y), 0.1), 20.0)

    # -- actions -----------------------------------------------------------------------------------
    def act(self, action: str) -> None:
        """One action of the key map (from a key, a pad button or a menu)."""
        s = self.settings
        link = self.link
        src = self.source
        if action == "help":
            self.overlay = None if self.overlay is not None and self.overlay.kind == "help" else \
                Overlay("help", mode=self.mode)
        elif action == "menu":
            self.open_menu()
        elif action == "toggle_hud":
            self.show_hud = not self.show_hud
        elif action == "screenshot":
            self.take_screenshot()
        elif action == "next_view":
            s.next_mode()
        elif action in ("view_orbit", "view_front", "view_split", "view_sonar"):
            s.mode = action.split("_")[1]
        elif action == "reset_camera":
            self.reset_camera()
            if link is not None:
                link.action("reset_camera")
        elif action == "pause":
            if link is not None:
                paused = (link.status or {}).get("state") == "paused"
                link.action("unpause" if paused else "pause")
        elif action in FORWARD_TO_RUNNER and link is not None:
            link.action(action)
        elif hasattr(src, "toggle_pause"):
            if action == "replay_pause":
                src.toggle_pause()
            elif action == "faster":
                src.faster(1)
            elif action == "slower":
                src.faster(-1)
            elif action == "seek+":
                src.seek(5.0)
            elif action == "seek-":
                src.seek(-5.0)
            elif action == "replay_start":
                src.seek(-math.inf)
            elif action in ("next_event", "previous_event") and hasattr(src, "jump_event"):
                src.jump_event(1 if action == "next_event" else -1)

    def say(self, text: str, seconds: float = 3.0) -> None:
        self.notice, self._notice_until = text, time.monotonic() + seconds

    def quit(self) -> None:
        if self.link is not None:
            self.link.action("quit")
        self.running = False

    def open_menu(self) -> None:
        items = ["Resume"]
        if self.link is not None:
            status = self.link.status or {}
            if status.get("exercise") is not None:
                items.append("Restart exercise")
            items.append("Exercise list")       # the runner sends the list when asked
            if status.get("state") == "running":
                self.link.action("pause")
        items.append("Quit")
        self.overlay = Overlay("menu", items=items, data={"title": "PAUSED" if self.link else "MENU"})

    def _choose(self, item: str) -> None:
        link = self.link
        kind = self.overlay.kind if self.overlay else ""
        if kind == "picker":
            entry = self.overlay.data["entries"][self.overlay.selected]
            self.overlay = None
            link.action("pick", scenario=entry["path"])
            return
        if kind == "briefing":
            self.overlay = None
            link.action("unpause")
            return
        self.overlay = None
        if item == "Resume":
            if link is not None and (link.status or {}).get("state") == "paused":
                link.action("unpause")
        elif item == "Restart exercise":
            link.action("restart")
        elif item == "Exercise list":
            link.action("menu_list")
        elif item == "Quit":
            self.quit()

    def _back(self) -> None:
        kind = self.overlay.kind
        if kind == "menu":
            self._choose("Resume")
        elif kind == "picker":
            self.quit()
        elif kind == "briefing":
            self.overlay = None
            self.open_menu()
        elif kind == "debrief":
            self._choose("Quit")

    def _menu_event(self, ev) -> None:
        """A modal overlay's input: keys, d-pad / left stick, A chooses, B or Start goes back."""
        pg = self._pg
        ov = self.overlay
        n = len(ov.items) if ov.kind != "picker" else len(ov.data.get("entries", []))
        move = 0
        if ev.type == pg.KEYDOWN:
            k = ev.key
            if k in self._menu_keys["up"]:
                move = -1
            elif k in self._menu_keys["down"]:
                move = 1
            elif k in self._menu_keys["choose"] or (ov.kind == "briefing" and k in self._codes.get("pause", [])):
                self._choose(ov.items[ov.selected] if ov.items else "")
                return
            elif k in self._menu_keys["back"]:
                self._back()
                return
            elif k in self._codes.get("help", []):
                self.overlay = Overlay("help", mode=self.mode)
                self._after_help = ov
                return
            elif ov.kind == "picker" and pg.K_1 <= k <= pg.K_9 and k - pg.K_1 < n:
                ov.selected = k - pg.K_1
        elif ev.type == pg.JOYHATMOTION:
            move = -int(ev.value[1])
        elif ev.type == pg.JOYAXISMOTION and self.link is not None and ev.axis == 1:
            v = float(ev.value)
            if abs(v) > 0.6 and abs(self._menu_axis) <= 0.6:
                move = 1 if v > 0 else -1
            self._menu_axis = v
        elif ev.type == pg.JOYBUTTONDOWN and self.link is not None:
            role = self.link.mapping.buttons.get(ev.button)
            if role == "reset_camera":            # A / cross
                self._choose(ov.items[ov.selected] if ov.items else "")
                return
            if role in ("heading_hold", "menu"):  # B / circle, Start
                self._back()
                return
        if move and n:
            ov.selected = (ov.selected + move) % n

    # -- the control channel --------------------------------------------------------------------
    def _serve_link(self, now: float) -> None:
        link = self.link
        for msg in link.poll():
            kind = msg["type"]
            if kind == "catalog":
                self.overlay = Overlay("picker", data={"entries": link.catalog})
            elif kind == "error" and self.overlay is not None and self.overlay.kind == "picker":
                self.overlay.data["error"] = link.errors[-1]
            elif kind == "started":
                self._load_scene(msg.get("scenario"))
                self.overlay = None
                self._briefed = None
                self._marks_seen.clear()
                self.frame.scene.set_contacts([])
            elif kind == "debrief":
                self.overlay = Overlay("debrief", items=["Restart exercise", "Exercise list", "Quit"],
                                       data={"card": link.debrief})
        status = link.status or {}
        self._contacts(status, now)
        attempt = (link.started or {}).get("attempt")
        if status.get("state") == "paused" and status.get("t", 1.0) == 0.0 and status.get("exercise") \
                and self._briefed != attempt and self.overlay is None:
            self._briefed = attempt
            self.overlay = Overlay("briefing", items=["Start"], data=self._briefing_of(link.started))
        if link.closed:
            self.running = False
        modal = self.overlay is not None and self.overlay.kind != "help"
        link.send_input(active=not modal)

    def _contacts(self, status: dict, now: float) -> None:
        """Marks where the ROV touched, a flash for a new touch, the instructor's fog."""
        marks = status.get("marks")
        if isinstance(marks, list):
            self.frame.scene.set_contacts(marks)
            for m in marks:
                key = tuple(m[:2]) if isinstance(m, list) and len(m) == 5 else None
                if key is not None and key not in self._marks_seen:
                    self._marks_seen.add(key)
                    self._flash_at, self._flash_text = now, str(m[1])
        fog = status.get("fog")
        self.frame.scene.fog_distance = fog if isinstance(fog, (int, float)) and math.isfinite(fog) \
            and not isinstance(fog, bool) and fog > 0 else None

    def _briefing_of(self, started) -> dict:
        from ..runner.formats.scenario import ScenarioError, load_scenario
        path = (started or {}).get("scenario")
        try:
            sc = load_scenario(path)
        except (ScenarioError, TypeError):
            return {"name": (started or {}).get("name", ""), "briefing": "", "objectives": []}
        ex = sc.exercise
        return {"name": sc.name, "briefing": ex.briefing if ex else sc.description,
                "objectives": [o.label for o in ex.objectives] if ex else []}

    def _load_scene(self, path) -> None:
        """The scene of the scenario the runner started (seabed, platform, exercise markers)."""
        if not path:
            return
        from .view import scene_config_of
        try:
            config = scene_config_of(path)
        except ValueError as exc:
            print(f"kaxan view: {exc}", file=sys.stderr)
            return
        self.config = config
        self.frame.scene.set_config(config)

    def save_screenshot(self, path) -> str:
        """Write what the window shows now as a PNG (an output like any other:
        :func:`kaxan.runner.common.outputs.save_image`, atomic, the outputs' file mode)."""
        import numpy as np
        from PIL import Image

        from ..runner.common.outputs import save_image
        w, h = self.size
        data = self.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        save_image(Image.fromarray(np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1]), path)
        return str(path)

    def take_screenshot(self) -> str | None:
        """F12: ``kaxan-view-<date>-<time>.png`` in :attr:`screenshot_dir` (created), said on
        the HUD; a folder that cannot be written is said there too (the window goes on)."""
        from pathlib import Path

        from ..runner.common.errors import KaxanError
        from ..runner.common.outputs import writable_dir
        stem = time.strftime("kaxan-view-%Y%m%d-%H%M%S")
        try:
            folder = writable_dir(Path(self.screenshot_dir))
            path, k = folder / f"{stem}.png", 2
            while path.exists():
                path, k = folder / f"{stem}-{k}.png", k + 1
            self.save_screenshot(path)
        except (KaxanError, OSError) as exc:
            print(f"kaxan view: screenshot not written: {exc}", file=sys.stderr)
            self.say(f"screenshot not written: {exc}", 6.0)
            return None
        print(f"wrote {path}")
        self.say(f"screenshot {path}")
        return str(path)

    def reset_camera(self) -> None:
        """Back to the stream's camera commands (thesis App. C.2 cross button)."""
        self.settings.angle_offset = self.settings.height_offset = 0.0
        self.settings.zoom = 1.0

    def _update(self, now: float, dt: float) -> None:
        pg = self._pg
        self.source.update(now)
        resets = getattr(self.source, "camera_resets", 0)
        if resets != self._resets_seen:
            self._resets_seen = resets
            self.reset_camera()
        if self.link is None:                  # a plain viewer moves its own camera
            keys = pg.key.get_pressed()
            dt = min(dt, 0.1)
            s = self.settings
            held = lambda action: any(keys[c] for c in self._codes.get(action, ()))  # noqa: E731
            s.angle_offset += keymap.ORBIT_RATE * dt * (held("orbit+") - held("orbit-"))
            s.height_offset += keymap.HEIGHT_RATE * dt * (held("height+") - held("height-"))
        if self.notice and now > self._notice_until:
            self.notice = ""
        if getattr(self, "_after_help", None) is not None and self.overlay is None:
            self.overlay, self._after_help = self._after_help, None
        self.state = self.source.state(now)
        if hasattr(self.source, "contact_marks"):           # a replay: the recorded touches
            from .hud import FLASH_TIME
            marks = self.source.contact_marks()
            self.frame.scene.set_contacts(marks)
            if marks and 0.0 <= self.source.sim_time - marks[-1][0] < FLASH_TIME:
                # flash as the replay passes it (simulated seconds: a paused replay keeps it lit)
                self._flash_at = now - (self.source.sim_time - marks[-1][0])
                self._flash_text = str(marks[-1][1])

    def hud_info(self, now: float) -> HudInfo:
        src = self.source
        if hasattr(src, "label"):
            link, ok = src.label(), True
        elif self.link is not None and self.overlay is not None and self.overlay.kind in ("picker", "debrief"):
            link, ok = "between runs", True
        elif src.link_ok(now):
            link, ok = f"LIVE {src.address}", True
        else:
            link, ok = f"NO SIGNAL  {src.address}", False
        rtf = src.real_time_factor() if ok else None
        timeline = src.timeline() if hasattr(src, "timeline") else None
        current = src.current() if hasattr(src, "current") else None
        session = self.link.status if self.link is not None else None
        footer = REPLAY_HELP if self.mode == keymap.REPLAY else (LIVE_HELP if self.link is not None else HELP)
        from .hud import FLASH_TIME
        flash = max(0.0, 1.0 - (now - self._flash_at) / FLASH_TIME)
        return HudInfo(state=self.state, link=link, link_ok=ok, fps=self.fps, rtf=rtf,
                       rejected=getattr(src, "rejected", 0), help=footer, session=session,
                       seabed=self.config.seabed_depth, current=current, overlay=self.overlay,
                       timeline=timeline, notice=self.notice, flash=flash, flash_text=self._flash_text)

    def _draw(self, now: float) -> None:
        self.frame.render(self.ctx.screen, self.state, self.settings, self.hud_info(now), hud=self.show_hud, now=now)


SOFTWARE_RENDER_SCALE = 0.5
HUD_INTERVAL = 0.05          # s: the window redraws its HUD at 20 Hz (hud.Hud.min_interval)
#: key map actions the pad/keyboard reader reports itself (see kaxan.runner.controls.gamepad)
_PAD_KEY_ACTIONS = ("toggle_heading_hold", "reset_camera", "resume", "rewind", "menu")
#: actions the window sends to the runner unchanged
FORWARD_TO_RUNNER = ("toggle_heading_hold", "resume", "rewind", "pad_added", "pad_removed")


def is_software(ctx) -> bool:
    """True for Mesa's CPU rasterizers (llvmpipe, softpipe, swrast), which pay per pixel."""
    renderer = str(ctx.info.get("GL_RENDERER", "")).lower()
    return any(name in renderer for name in ("llvmpipe", "softpipe", "swrast", "software"))
