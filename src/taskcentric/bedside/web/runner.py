"""The simulated bedside in real time: one world, one system, stepped at wall speed.

:class:`BedsideRunner` builds the simulated room, the devices and the
:class:`~taskcentric.bedside.system.BedsideSystem` through the functions ``bedside
run`` builds with (:func:`~taskcentric.bedside.run.build_bedside`: the bed lowest and
flat, the robot about 1 m from its side, facing it and looking at the tag; TOC's
lookups chosen among by :func:`~taskcentric.bedside.run.system_selector`), so the
page chooses the configurations the command would, and runs two threads:

* the **control loop**: every ``DT / speed`` seconds of wall time (``DT`` =
  0.1 s of simulated time) the manual controls tick, the system steps, then
  the world. A command from the page runs the next cycle at once instead of
  at its scheduled time, and the schedule is kept (that slot is then skipped):
  the effect of a command shows within milliseconds while simulated time
  never runs more than one cycle ahead of the wall clock;
* the **camera**: the head camera at ``camera_fps``: the scene's state is copied
  under the lock and drawn, JPEG-encoded, by a child process
  (:mod:`~taskcentric.bedside.web.camera`), then handed to the server.

Everything the system and the devices do happens under one lock, in the
control thread; the server only queues commands (:meth:`submit`). The cycle
never holds the lock while it waits for the planner or for TOC's online
selection (both work on copies: the sensed PDDL state, the estimated offsets),
so a page's RUN-STOP or state never waits for them.

RUN-STOP and its reset change the latch at once, in the order the server
receives them (:meth:`latch_run_stop`, :meth:`reset`: the system's latch lock,
never the cycle's), so a reset never clears a RUN-STOP that came after it;
:meth:`hold_stopped` then stops every device under the lock, within one cycle.

TOC's lookup for a task is built the first time the task is started (a few
seconds to minutes, by the budget; cached after that), in a thread of its
own, with its progress in the state; the task starts when it is ready, and
only if the page that pressed Start still controls the robot: the Start is
dropped (and the page told so) when that page closes, goes silent, releases
control, or RUN-STOP latches.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import math
import queue
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from taskcentric.bedside.web.protocol import TASK_NAMES
from taskcentric.bedside.web.teleop import Teleop, TeleopRefused

SWITCH_INTERVAL_S = 0.001  # Python's default is 0.005 [s]
SelectFactory = Callable[[str, Callable[[int, int, str], None]], Callable]


# commands that move something or start a task: refused when a RUN-STOP was pressed after
# they were sent, or RUN-STOP was latched when they were sent (a reset in between does not
# bring them back)
MOTION_KINDS = frozenset({"step", "hold", "look_at", "drive_toward", "start", "confirm"})


@dataclass
class Command:
    """A validated page message for the control thread, and its answer; ``run_stops`` and
    ``latched``: the system's RUN-STOP count and latch when it was sent; ``controls``: the
    runner's count of lost controllers then."""

    message: Any
    future: cf.Future = field(default_factory=cf.Future)
    run_stops: int = 0
    latched: bool = False
    controls: int = 0


class SimCamera:
    """The head camera of a simulated world, for the page: drawn in a child process
    (:class:`~.camera.CameraProcess`) from the world's state copied under the lock."""

    def __init__(self, world, lock, width: int = 480, height: int = 360):
        self.world = world
        self.lock = lock
        self.width, self.height = width, height
        self._proc = None
        from taskcentric.bedside.sim.head import CAMERA

        self.camera = CAMERA
        self.fovy_deg = float(world.model.cam_fovy[world.model.camera(CAMERA).id])

    def capture_jpeg(self) -> tuple[bytes, float, float]:
        """``(JPEG, wall time [s since the epoch], simulated time [s])`` of one frame."""
        from taskcentric.bedside.web.camera import CameraProcess

        if self._proc is None:
            self._proc = CameraProcess(self.world.model, self.camera, self.width, self.height)
        with self.lock:
            self.world.sync()
            d = self.world.data
            state = (d.qpos.copy(), d.mocap_pos.copy(), d.mocap_quat.copy())
            wall, sim = time.time(), self.world.time
        return self._proc.draw(*state), wall, sim

    def close(self) -> None:
        if self._proc is not None:
            self._proc.close()
            self._proc = None

    def ray(self, u: float, v: float) -> tuple[np.ndarray, np.ndarray]:
        """The room-frame ray ``(origin (3,), direction (3,))`` through image point
        ``(u, v)`` in [0, 1] (MuJoCo cameras look along their -z, y up). Call under
        the lock."""
        w = self.world
        w.sync()
        cid = w.model.camera(self.camera).id
        f = 0.5 / math.tan(math.radians(self.fovy_deg) / 2)
        aspect = self.width / self.height
        d_cam = np.array([(u - 0.5) * aspect, -(v - 0.5), -f])
        R = w.data.cam_xmat[cid].reshape(3, 3)
        d = R @ d_cam
        return w.data.cam_xpos[cid].copy(), d / np.linalg.norm(d)


def default_select_factory(room: str, person: str, *, budget: str,
                           workers: int) -> SelectFactory:
    """``bedside run``'s selection (:func:`~taskcentric.bedside.run.system_selector`) of
    each task, its lookup built on first use with its progress reported."""

    def factory(task: str, progress: Callable[[int, int, str], None]):
        from taskcentric.bedside.lookups import SAMPLES
        from taskcentric.bedside.run import system_selector

        total = SAMPLES[budget]
        return system_selector(task, room, person, budget=budget, workers=workers,
                               progress=lambda done, note="": progress(done, total, str(note)))

    return factory


class BedsideRunner:
    """The simulated bedside, its system and its manual controls, in real time.

    Args:
        room: a room with the robotic bed (name or file).
        person: a built-in person or a person file.
        select_factory: ``(task, progress) -> select`` for TOC's lookup of a task;
            the default is ``bedside run``'s selection, on the cached lookup of
            ``budget`` (:func:`default_select_factory`).
        budget: the lookup budget (``quick`` or ``paper``) of the default factory.
        seed: the seed of the sensors' noise (as ``bedside run --seed``).
        shift_x, shift_y: the person's shift along and across the bed from where the
            system assumes them [m] (as ``bedside run --shift-x``, ``--shift-y``).
        speed: simulated seconds per wall second (1: real time; tests go faster).
        camera_fps: frames per second of wall time (0: no camera).
        camera_size: ``(width, height)`` [px].
        on_state, on_frame, on_pressure: called from the runner's threads with a JSON
            text (every cycle), a camera frame (``bytes`` as
            :func:`~.protocol.pack_frame`) and a JSON text (once a second).
    """

    def __init__(self, room: str = "bed", person: str = "mannequin", *,
                 select_factory: SelectFactory | None = None, budget: str = "quick",
                 workers: int = 1, seed: int = 0, shift_x: float = 0.0,
                 shift_y: float = 0.0, speed: float = 1.0,
                 camera_fps: float = 10.0, camera_size: tuple[int, int] = (480, 360),
                 on_state: Callable[[str], None] | None = None,
                 on_frame: Callable[[bytes], None] | None = None,
                 on_pressure: Callable[[str], None] | None = None) -> None:
        from taskcentric.bedside.sim.world import DT

        self.room, self.person = room, person
        self.speed = float(speed)
        self.period = DT / self.speed
        self.dt = DT
        self.camera_fps = float(camera_fps)
        self.on_state = on_state or (lambda s: None)
        self.on_frame = on_frame or (lambda b: None)
        self.on_pressure = on_pressure or (lambda s: None)
        self.select_factory = select_factory or default_select_factory(
            room, person, budget=budget, workers=workers)
        self.lock = threading.RLock()
        self._queue: queue.SimpleQueue[Command] = queue.SimpleQueue()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._selectors: dict[str, Callable] = {}
        self.lookup: dict[str, Any] = {"task": None, "state": "none"}
        self._pending_start: str | None = None
        self.notice = ""  # what the page should know (a Start that was cancelled)
        self.controllers_lost = 0  # connection_lost calls: queued motions before it are void
        self.planning = False  # the cycle waits for the planner or the selection
        self.cycles = 0
        self.cycle_ms: list[float] = []
        self.frames = 0
        self.seq = 0
        self.connection_note = ""
        self.build(seed, shift_x, shift_y)
        self.camera = SimCamera(self.world, self.lock, *camera_size)
        self.teleop = Teleop(self.system, camera_ray=self.camera.ray,
                             fovy_deg=self.camera.fovy_deg,
                             aspect=camera_size[0] / camera_size[1], clock=time.monotonic)

    # ------------------------------------------------------------------ building
    def build(self, seed: int, shift_x: float = 0.0, shift_y: float = 0.0) -> None:
        """The world, the devices and the system, by ``bedside run``'s builder; the robot
        starts on the person's right (no task is chosen yet; most lookups' side)."""
        from taskcentric.bedside.run import RunSpec, build_bedside

        spec = RunSpec(task="feeding", room=self.room, person=self.person, shift_x=shift_x,
                       shift_y=shift_y, seed=seed)
        bedside = build_bedside(spec, self._select, side=-1.0, planner_call=self._unlocked,
                                dt=self.dt)
        self.world, self.devices, self.system = bedside.world, bedside.devices, bedside.system

    def _select(self, offsets: Mapping[str, float]):
        return self._unlocked(self._selectors[self.system.task_name])(offsets)

    def _unlocked(self, fn: Callable) -> Callable:
        """``fn`` called with the lock released: the planner and TOC's selection work on
        their arguments only (the sensed state, the offsets), and can take a second;
        meanwhile RUN-STOP, the camera and the page's state do not wait for them. The
        control cycle holds the lock once; a caller that does not hold it calls ``fn``
        as it is."""

        def call(*args: Any, **kwargs: Any) -> Any:
            try:
                self.lock.release()
            except RuntimeError:  # not held by this thread
                return fn(*args, **kwargs)
            self.planning = True
            try:
                return fn(*args, **kwargs)
            finally:
                self.lock.acquire()
                self.planning = False

        return call

    # ------------------------------------------------------------------ threads
    def start(self) -> None:
        """Start the control loop and the camera (and import the planner meanwhile).

        The interpreter's switch interval becomes :data:`SWITCH_INTERVAL_S`: while the
        planner's Python runs in the control thread, the server's thread, with a
        RUN-STOP to latch and show, gets the interpreter within 1 ms, not 5 ms, at each
        of the hand-overs between its threads."""
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        threading.Thread(target=self._warm_planner, name="planner-import", daemon=True).start()
        t = threading.Thread(target=self._control_loop, name="bedside-control", daemon=True)
        self._threads.append(t)
        t.start()
        if self.camera_fps > 0:
            c = threading.Thread(target=self._camera_loop, name="bedside-camera", daemon=True)
            self._threads.append(c)
            c.start()

    def stop(self) -> None:
        """Stop every motion and the threads (the server's shutdown)."""
        self.run_stop("server stopping")
        self._stop.set()
        self._wake.set()
        for t in self._threads:
            t.join(timeout=5.0)

    def submit(self, message: Any) -> cf.Future:
        """Queue a validated page message for the control thread; the future gives the
        answer (``None``, or raises :class:`TeleopRefused` with why)."""
        s = self.system
        cmd = Command(message, run_stops=s.run_stops, latched=s.latched,
                      controls=self.controllers_lost)
        self._queue.put(cmd)
        self._wake.set()
        return cmd.future

    def latch_run_stop(self, source: str = "page") -> int:
        """RUN-STOP's latch, at once and without the lock (the server calls it as each
        message arrives, so latch changes keep their order): the control cycle holds
        every device from its next check on, a pending Start is dropped. Follow with
        :meth:`hold_stopped` to stop the devices now and show it."""
        seq = self.system.latch(source)
        self._drop_pending_start("RUN-STOP was pressed")
        return seq

    def hold_stopped(self, *, wait: bool = True) -> bool:
        """Every device stopped, the running step cancelled (under the lock, which the
        cycle never holds for longer than one cycle), and the state sent to the pages.
        With ``wait=False`` only if the lock is free now (the server's thread then does
        it at once, without handing it to another thread); returns whether it was done."""
        if not self.lock.acquire(blocking=wait):
            return False
        try:
            self.teleop.motion = None
            self.system.hold_latched()
            self._publish_state()
        finally:
            self.lock.release()
        return True

    def run_stop(self, source: str = "page") -> None:
        """RUN-STOP now: latched at once, every device stopped before this returns;
        latched until a reset that comes after it."""
        self.latch_run_stop(source)
        self.hold_stopped()

    def reset(self) -> bool:
        """Reset RUN-STOP at once (it clears the RUN-STOPs received before it; the paused
        task continues at the next cycle unless RUN-STOP is pressed again first)."""
        done = self.system.reset()
        self._wake.set()
        return done

    def connection_lost(self, why: str) -> None:
        """The controlling page went away, went silent or released control: stop every
        motion and drop a Start that has not begun. If anything was moving or the task
        was running, RUN-STOP latches (nothing resumes by itself)."""
        with self.lock:
            self.controllers_lost += 1
            self._drop_pending_start(why)
            was_moving = self.teleop.motion is not None or self._anything_moving()
            self.teleop.stop_motion()
            if was_moving or self.system.status in ("running", "waiting"):
                self.system.run_stop(f"connection lost ({why})")
            self.connection_note = why
            self._publish_state()

    def active(self) -> bool:
        """Whether anything moves, runs or is about to start (read without the lock, for
        the server's deadman: a silent controller is stopped again if so)."""
        s = self.system
        return (self.teleop.motion is not None or self._pending_start is not None
                or s.status in ("running", "waiting")
                or any(c.kind == "start" for c in list(s.inbox)) or self._anything_moving())

    def _drop_pending_start(self, why: str) -> None:
        """Forget a Start that waits for its lookup or for the next cycle (the lookup
        itself is still built and cached)."""
        task = self._pending_start
        self._pending_start = None
        inbox = self.system.inbox
        queued = [c for c in list(inbox) if c.kind == "start"]
        for c in queued:
            try:
                inbox.remove(c)
            except ValueError:  # the cycle took it meanwhile (it then sees the latch)
                pass
        names = [task] if task else [str(c.data.get("task", "")) for c in queued]
        if names and names[0]:
            self.notice = (f"The start of {names[0].replace('_', ' ')} was cancelled: {why}. "
                           "Nothing moved; press Start to begin again.")
            self.system.trace.log("message", text=f"start of {names[0]} cancelled: {why}")

    @staticmethod
    def _warm_planner() -> None:
        """Import Unified Planning and read the domain in the background: the first plan
        of a process would otherwise pay for them (seconds) inside a control cycle.
        Imports only (thread-safe); the control thread plans."""
        import importlib

        try:
            for name in ("unified_planning.shortcuts", "unified_planning.io",
                         "unified_planning.engines", "unified_planning.plans",
                         "up_fast_downward"):
                importlib.import_module(name)
            from taskcentric.bedside.planning import default_domain

            default_domain()
        except Exception:  # noqa: BLE001 - the real Start reports planning problems
            pass

    def _control_loop(self) -> None:
        next_due = time.monotonic() + self.period
        pulled = False  # the next scheduled cycle already ran early for a command
        while not self._stop.is_set():
            self._wake.wait(max(0.0, next_due - time.monotonic()))
            self._wake.clear()
            if self._stop.is_set():
                break
            handled = self._handle_commands()
            now = time.monotonic()
            if now >= next_due:
                if not pulled:
                    self._cycle()
                pulled = False
                next_due += self.period
                if next_due < now:  # behind (a long plan): no burst of cycles to catch up
                    next_due = now + self.period
            elif handled and not pulled:
                self._cycle()
                pulled = True

    def _handle_commands(self) -> bool:
        moved = False
        while True:
            try:
                cmd = self._queue.get_nowait()
            except queue.Empty:
                return moved
            with self.lock:
                try:
                    self._check_not_stopped(cmd)
                    moved |= bool(self._apply(cmd.message))
                    cmd.future.set_result(None)
                except TeleopRefused as e:
                    cmd.future.set_exception(e)
                except Exception as e:  # noqa: BLE001 - reported to the page, loop goes on
                    self.system.trace.log("message", text=f"web command failed: {e!r}")
                    cmd.future.set_exception(TeleopRefused(f"the command failed: {e}"))

    def _check_not_stopped(self, cmd: Command) -> None:
        """A motion or a Start sent before a RUN-STOP, or while one was latched, is not
        carried out, whatever happened since (a reset)."""
        if cmd.message.type not in MOTION_KINDS:
            return
        if self.system.run_stops != cmd.run_stops:
            raise TeleopRefused("cancelled: RUN-STOP was pressed after this was sent")
        if self.controllers_lost != cmd.controls:
            raise TeleopRefused("cancelled: the page that sent this lost control of the "
                                "robot (closed, silent or released) before it was carried out")
        if cmd.latched:
            raise TeleopRefused("RUN-STOP is latched: press Reset RUN-STOP first (this was "
                                "sent while it was latched)")

    def _apply(self, m: Any) -> bool:
        """Act on one message (under the lock); True if it commands a motion."""
        s, t = self.system, self.teleop
        kind = m.type
        if kind == "step":
            t.step(m.control, m.size)
        elif kind == "hold":
            t.hold(m.control, m.size)
        elif kind == "release":
            t.release()
        elif kind == "look_at":
            t.look_at(m.u, m.v)
        elif kind == "drive_toward":
            t.drive_toward(m.u, m.v, m.size)
        elif kind == "start":
            if s.latched:
                raise TeleopRefused("RUN-STOP is latched: press Reset RUN-STOP first")
            self.notice = ""
            self._start_task(TASK_NAMES[m.task])
        elif kind == "undo":
            t.stop_motion()
            self._pending_start = None
            s.command("undo")
        elif kind == "done":
            s.command("done")
        elif kind == "confirm":
            if not s._pending_question:
                raise TeleopRefused("the system is not asking anything now")
            s.command("confirm", yes=bool(m.yes))
        elif kind == "reset":
            self.reset()
        else:
            raise TeleopRefused(f"{kind} is not a command")
        return True

    def _start_task(self, task: str) -> None:
        if task in self._selectors:
            self.system.command("start", task=task)
            return
        if self.lookup.get("state") == "building":
            raise TeleopRefused(f"the lookup for {self.lookup['task']} is still being built")
        self._pending_start = task
        self.lookup = {"task": task, "state": "building", "done": 0, "total": None,
                       "message": "building TOC's lookup for this task (once; cached)"}

        def progress(done: int, total: int, note: str) -> None:
            self.lookup = {**self.lookup, "done": done, "total": total, "note": note}

        def build() -> None:
            try:
                sel = self.select_factory(task, progress)
            except Exception as e:  # noqa: BLE001 - shown on the page
                self.lookup = {"task": task, "state": "failed", "message": str(e)}
                return
            with self.lock:
                self._selectors[task] = sel
                self.lookup = {"task": task, "state": "ready", "message": "lookup ready"}
                if self._pending_start == task and not self.system.latched:
                    self.system.command("start", task=task)
                self._pending_start = None
            self._wake.set()

        threading.Thread(target=build, name=f"lookup-{task}", daemon=True).start()

    def _anything_moving(self) -> bool:
        from taskcentric.bedside.devices import Motion

        r = self.system.robot
        states = [self.devices.bed.state, r.base.state, r.torso.state, r.head.state,
                  *(a.state for a in r.arms.values())]
        return any(st.motion == Motion.MOVING for st in states)

    def _cycle(self) -> None:
        t0 = time.perf_counter()
        with self.lock:
            try:
                self.teleop.tick()
                self.system.step(self.dt)
                self.teleop.after_system_step()
                if self.system.latched:  # pressed during this cycle: nothing moves on
                    self.teleop.motion = None
                    self.system.hold_latched()
                self.world.step(self.dt)
            except Exception as e:  # noqa: BLE001 - a bug must stop the robot, not the loop
                self.system.trace.log("message", text=f"internal error in the control "
                                      f"cycle: {e!r}; RUN-STOP latched")
                self.teleop.motion = None
                self.system.run_stop(f"internal error: {e!r}")
                self.connection_note = f"internal error: {e}"
            self.cycles += 1
            self._publish_state()
            if self.cycles % max(1, round(1.0 / self.period)) == 0:
                self._publish_pressure()
        self.cycle_ms.append(1e3 * (time.perf_counter() - t0))
        if len(self.cycle_ms) > 600:
            del self.cycle_ms[:300]

    # ------------------------------------------------------------------ the stream
    def state(self) -> dict[str, Any]:
        """The page's state: the system's snapshot, the devices and the manual controls
        (call under the lock)."""
        s = self.system
        snap = s.snapshot()
        r = s.robot
        base = r.base.state
        th = base.pose[2]
        arms = {}
        for side, arm in r.arms.items():
            st = arm.state
            p = np.asarray(st.world_T_tool)[:3, 3]
            d = p[:2] - np.array(base.pose[:2])
            local = (math.cos(th) * d[0] + math.sin(th) * d[1],
                     -math.sin(th) * d[0] + math.cos(th) * d[1], float(p[2]))
            arms[side] = {"position": [float(v) for v in p], "in_base": list(local),
                          "motion": st.motion.value, "message": st.message}
        head = r.head.state
        torso = r.torso.state
        cur = s.current
        self.seq += 1
        return {
            "type": "state", "seq": self.seq, "wall_s": time.time(), **snap,
            "states": [dict(x) for x in s.states[-12:]],
            "arm_side": s.arm_side,
            "step_elapsed_s": None if cur is None else cur.elapsed,
            "devices": {
                "arms": arms,
                "head": {"pan": head.position[0], "tilt": head.position[1],
                         "motion": head.motion.value},
                "torso": {"height": torso.position[0], "motion": torso.motion.value},
                "base": {"pose": list(base.pose), "motion": base.motion.value,
                         "message": base.message},
            },
            "teleop": self.teleop.status(),
            "lookup": dict(self.lookup),
            "notice": self.notice or None,
            "planning": self.planning,
            "speed": self.speed,
            "connection_note": self.connection_note,
        }

    def _publish_state(self) -> None:
        self.on_state(_dumps(self.state()))

    def pressure(self) -> dict[str, Any] | None:
        """The mat's image (rows from the head end, columns from the person's right) and
        the estimated head on it, in taxel units (call under the lock)."""
        img = self.devices.mat.read()
        if img is None:
            return {"type": "pressure", "taxels": None, "occupied": None}
        taxels = np.asarray(img.taxels, dtype=float)
        head = None
        he = self.system.head_estimate
        if he is not None:
            from taskcentric.bedside.pressure import geometry_of

            g = geometry_of(img)
            est = getattr(self.system.estimator, "estimate", lambda: None)()
            if est is not None and hasattr(est, "u"):
                u, v = float(est.u), float(est.v)
            else:
                uu, vv, _ = g.bed_to_uv(np.array([[he[0], he[1], 0.0]]))
                u, v = float(np.ravel(uu)[0]), float(np.ravel(vv)[0])
            head = {"row": u / g.pitch, "col": v / g.pitch + g.cols / 2}
        return {"type": "pressure", "rows": taxels.shape[0], "cols": taxels.shape[1],
                "max": float(taxels.max()), "taxels": np.round(taxels, 1).ravel().tolist(),
                "head": head, "occupied": self.devices.mat.occupied()}

    def _publish_pressure(self) -> None:
        self.on_pressure(_dumps(self.pressure()))

    def _camera_loop(self) -> None:
        from taskcentric.bedside.web.protocol import pack_frame

        period = 1.0 / self.camera_fps
        next_t = time.monotonic()
        try:
            while not self._stop.is_set():
                try:
                    jpeg, wall, sim = self.camera.capture_jpeg()
                except (RuntimeError, OSError) as e:  # the page says no pictures come
                    if not self._stop.is_set():
                        with self.lock:
                            self.system.trace.log("message", text=f"camera stopped: {e}")
                        self.connection_note = f"camera stopped: {e}"
                    return
                self.frames += 1
                self.on_frame(pack_frame(jpeg, self.frames, wall, sim, self.camera.width,
                                         self.camera.height))
                next_t += period
                delay = next_t - time.monotonic()
                if delay < 0:
                    next_t = time.monotonic()
                self._stop.wait(max(0.0, delay))
        finally:
            self.camera.close()


def _dumps(obj: Any) -> str:
    """JSON for the page: NaN and infinities (which JSON lacks) become null."""
    try:
        return json.dumps(obj, default=_json_default, allow_nan=False)
    except ValueError:
        return json.dumps(_finite(obj), default=_json_default, allow_nan=False)


def _finite(o: Any) -> Any:
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())
    return o


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return str(o)
