"""The bedside page's numbers (issue 10), measured through the WebSocket as a page sees them.

    python benchmarks/bench_web.py --json docs/benchmarks/web.json [--trials 40]

The server runs in this process (:class:`~taskcentric.bedside.web.server.BackgroundServer`
on loopback, real time, head camera at 10 frames a second); a WebSocket client
(the ``websockets`` package) plays the page:

1. **Command to visible effect**: a step of the spine, the head, the bed or the
   base (XS), sent at random moments (0.25-0.45 s apart, so at every phase of the
   10 Hz control cycle); the time until the first ``state`` message in which that
   device's position has changed. Also the time to the command's ``ack``. Measured
   with the system idle and again while the bed moves. Target: p95 <= 100 ms.
2. **RUN-STOP**: a bed, base or arm motion is started; once it moves, ``run_stop``
   is sent; the time until the first state that says RUN-STOP is latched and the
   device stopped, how far the device moved between the press and that state (at
   most one control cycle's motion) and after it (read from the simulation's truth
   in this process: after the stop it must not move at all) [m or rad].
   Target: stopped within one control cycle (<= 100 ms).
3. **Camera while the planner and the bed run**: feeding is started (TOC's quick
   lookup, built on first use and cached), the bed-motion question answered, and for
   ``--camera-s`` seconds of the setup (planning, the bed's head rest rising, the
   base driving) every frame is received and decoded (JPEG, as a page shows it):
   frames a second and each frame's age when decoded (now minus its capture time).
   Targets: >= 5 frames a second, age <= 200 ms.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import asyncio  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import random  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from _common import write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.bedside.web.protocol import unpack_frame  # noqa: E402
from taskcentric.bedside.web.runner import BedsideRunner  # noqa: E402
from taskcentric.bedside.web.server import BackgroundServer  # noqa: E402

# control -> how to read its device's position from a state message
PROBES = {
    "spine.up": lambda s: s["devices"]["torso"]["height"],
    "spine.down": lambda s: s["devices"]["torso"]["height"],
    "look.left": lambda s: s["devices"]["head"]["pan"],
    "look.right": lambda s: s["devices"]["head"]["pan"],
    "drive.back": lambda s: s["devices"]["base"]["pose"][1],
    "drive.forward": lambda s: s["devices"]["base"]["pose"][1],
    "bed.leg_rest.up": None,  # sensed with noise: judged by the truth below
}
MOVED = 1e-5


def pct(xs, q):
    return float(np.percentile(np.asarray(xs, dtype=float), q)) if xs else float("nan")


def summary(xs):
    return {"n": len(xs), "p50_ms": pct(xs, 50), "p95_ms": pct(xs, 95), "max_ms": max(xs)
            if xs else float("nan")}


class Page:
    """A WebSocket client that keeps the latest state and timestamps every message."""

    def __init__(self, url: str, token: str) -> None:
        self.url, self.token = url, token
        self.state: dict | None = None
        self.state_time = 0.0
        self.waiters: list = []
        self.frames: list[tuple[float, float]] = []  # (received [s epoch], capture [s epoch])
        self.decode_ms: list[float] = []
        self.answers: dict[int, tuple[float, dict]] = {}
        self.record_frames = False
        self._id = 1

    async def __aenter__(self):
        import websockets

        self.ws = await websockets.connect(self.url, max_size=2**22)
        await self.ws.send(json.dumps({"type": "hello", "token": self.token}))
        self.reader = asyncio.create_task(self._read())
        self.pinger = asyncio.create_task(self._ping())
        while self.state is None:
            await asyncio.sleep(0.01)
        return self

    async def __aexit__(self, *exc):
        self.pinger.cancel()
        self.reader.cancel()
        await self.ws.close()

    async def _ping(self):
        while True:
            await self.send({"type": "ping", "t": 0.0})
            await asyncio.sleep(0.25)

    async def _read(self):
        from PIL import Image

        async for m in self.ws:
            now = time.time()
            if isinstance(m, bytes):
                if self.record_frames:
                    head, jpeg = unpack_frame(m)
                    t0 = time.perf_counter()
                    Image.open(io.BytesIO(jpeg)).convert("RGB").load()
                    self.decode_ms.append(1e3 * (time.perf_counter() - t0))
                    self.frames.append((time.time(), head["wall_s"]))
                continue
            d = json.loads(m)
            if d["type"] == "state":
                self.state, self.state_time = d, now
                for w in list(self.waiters):
                    pred, fut = w
                    if not fut.done() and pred(d):
                        fut.set_result(now)
                        self.waiters.remove(w)
            elif d["type"] in ("ack", "error") and d.get("id") is not None:
                self.answers[d["id"]] = (now, d)

    async def send(self, msg: dict) -> tuple[int, float]:
        msg = {**msg, "id": self._id}
        self._id += 1
        t = time.time()
        await self.ws.send(json.dumps(msg))
        return msg["id"], t

    async def until(self, pred, timeout=5.0, since: float = 0.0) -> float:
        """When a state satisfying ``pred`` arrived (the latest, if it arrived after
        ``since``, or the next ones)."""
        if self.state_time >= since and pred(self.state):
            return self.state_time
        fut = asyncio.get_running_loop().create_future()
        self.waiters.append((pred, fut))
        return await asyncio.wait_for(fut, timeout)


async def command_latency(page: Page, runner: BedsideRunner, trials: int, rng) -> dict:
    """Send XS steps at random moments; the time to the first state showing the motion."""
    effect, ack = [], []
    controls = ["spine.up", "spine.down", "look.left", "look.right", "drive.back",
                "drive.forward"]
    for i in range(trials):
        c = controls[i % len(controls)]
        probe = PROBES[c]
        before = probe(page.state)
        await asyncio.sleep(rng.uniform(0.25, 0.45))
        mid, t0 = await page.send({"type": "step", "control": c, "size": "XS"})
        try:
            t1 = await page.until(lambda s, p=probe, b=before: abs(p(s) - b) > MOVED, 3.0,
                                  since=t0)
        except TimeoutError:
            continue  # refused (a limit); counted by n
        effect.append(1e3 * (t1 - t0))
        for _ in range(100):
            if mid in page.answers:
                ack.append(1e3 * (page.answers[mid][0] - t0))
                break
            await asyncio.sleep(0.005)
    return {"effect": summary(effect), "ack": summary(ack), "sent": trials}


async def run_stop_latency(page: Page, runner: BedsideRunner, trials: int, rng) -> dict:
    """Start a motion, press RUN-STOP once it moves; latency and motion after the stop."""
    out: dict[str, dict] = {}
    w = runner.world
    kinds = {
        "bed": (("bed.head_rest.up",), lambda: w.get("bed/head_rest"),
                lambda s: s["bed"]["motion"] == "stopped"),
        "base": (("drive.back", "drive.forward"), lambda: (w.get("base_x"), w.get("base_y")),
                 lambda s: s["devices"]["base"]["motion"] == "stopped"),
        "arm": (("hand.right.down", "hand.right.up"), lambda: tuple(w.arm_q("right")),
                lambda s: s["devices"]["arms"]["right"]["motion"] == "stopped"),
    }
    # the right hand out of the tuck first (set up in this process, not through the page):
    # from the ready posture it can move up and down
    from taskcentric.bedside.devices import Motion
    from taskcentric.bedside.web.teleop import ready_posture

    arm = runner.system.robot.arms["right"]
    with runner.lock:
        arm.move_joints(ready_posture(arm, runner.system.home_q("right")))
    for _ in range(300):
        if arm.state.motion != Motion.MOVING:
            break
        await asyncio.sleep(0.05)
    for name, (controls, truth, stopped) in kinds.items():
        lat, after, between = [], [], []
        for i in range(trials):
            control = controls[i % len(controls)]
            await page.send({"type": "reset"})
            await page.until(lambda s: not s["latched"], 3.0)
            await page.send({"type": "hold", "control": control, "size": "L"})
            refresh = asyncio.create_task(_refresh(page, control))
            start = truth()
            await asyncio.sleep(0.3 + rng.uniform(0.0, 0.2))
            moved = truth() != start
            _, t0 = await page.send({"type": "run_stop"})
            t_press = truth()
            try:
                t1 = await page.until(lambda s, f=stopped: s["latched"] and f(s), 3.0,
                                      since=t0)
            finally:
                refresh.cancel()
            lat.append(1e3 * (t1 - t0))
            t_stopped = truth()  # the truth once the page sees it stopped
            between.append(float(np.abs(np.subtract(t_stopped, t_press)).max()))
            await asyncio.sleep(0.5)
            a, b = np.atleast_1d(np.array(t_stopped, dtype=float)), np.atleast_1d(
                np.array(truth(), dtype=float))
            after.append(float(np.abs(b - a).max()) if moved else float("nan"))
        moved_after = [x for x in after if x == x]
        out[name] = {**summary(lat), "moved_before_press": len(moved_after),
                     "max_motion_after_stop": max(moved_after) if moved_after else None,
                     "max_motion_press_to_stop": max(between) if between else None}
    await page.send({"type": "reset"})
    return out


async def _refresh(page: Page, control: str) -> None:
    while True:
        await asyncio.sleep(0.15)
        await page.send({"type": "hold", "control": control, "size": "L"})


async def camera_under_load(page: Page, runner: BedsideRunner, seconds: float) -> dict:
    """Feeding's setup runs (planner, bed, base) while every frame is received."""
    await page.send({"type": "start", "task": "FEEDING"})
    t_start = time.time()
    while runner.system.status != "running" and time.time() - t_start < 600:
        await asyncio.sleep(0.1)  # the lookup may be built first
    page.frames.clear()
    page.decode_ms.clear()
    page.record_frames = True
    t0 = time.time()
    steps = set()
    answered = False
    while time.time() - t0 < seconds:
        s = page.state
        if s.get("step"):
            steps.add(s["step"])
        if s.get("question") and not answered:
            await page.send({"type": "confirm", "yes": True})
            answered = True
        await asyncio.sleep(0.05)
    page.record_frames = False
    wall = time.time() - t0
    ages = [1e3 * (rx - cap) for rx, cap in page.frames]
    shown = [a + d for a, d in zip(ages, page.decode_ms)]
    bed_moved = runner.world.get("bed/head_rest")
    await page.send({"type": "undo"})
    return {"seconds": wall, "frames": len(page.frames), "fps": len(page.frames) / wall,
            "age_received": summary(ages), "age_shown": summary(shown),
            "decode": summary(page.decode_ms), "steps_seen": sorted(steps),
            "bed_head_rest_deg_at_end": float(np.degrees(bed_moved)),
            "control_cycle_ms": summary(list(runner.cycle_ms))}


async def bench(args) -> dict:
    rng = random.Random(args.seed)
    runner = BedsideRunner("bed", "mannequin", budget="quick", camera_fps=args.fps)
    with BackgroundServer(runner) as srv:
        async with Page(srv.ws_url, srv.token) as page:
            await asyncio.sleep(1.0)
            idle = await command_latency(page, runner, args.trials, rng)
            # again while the bed moves (its head rest by 60 deg: 24 s)
            await page.send({"type": "step", "control": "bed.head_rest.up", "size": "L"})
            busy = await command_latency(page, runner, args.trials // 2, rng)
            with runner.lock:
                runner.system.command("teleop", device="bed",
                                      head_rest=runner.devices.bed.state.head_rest)
            stop = await run_stop_latency(page, runner, args.stop_trials, rng)
    # a fresh bedside (robot, bed and head where a task starts) for the camera under load
    runner = BedsideRunner("bed", "mannequin", budget="quick", camera_fps=args.fps)
    with BackgroundServer(runner) as srv:
        async with Page(srv.ws_url, srv.token) as page:
            await asyncio.sleep(1.0)
            camera = await camera_under_load(page, runner, args.camera_s)
    return {"command_idle": idle, "command_while_bed_moves": busy, "run_stop": stop,
            "camera": camera}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40, help="commands per latency phase")
    ap.add_argument("--stop-trials", type=int, default=8, help="RUN-STOPs per device")
    ap.add_argument("--camera-s", type=float, default=60.0,
                    help="seconds of the feeding setup to receive frames for")
    ap.add_argument("--fps", type=float, default=10.0, help="the camera's frame rate")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    res = asyncio.run(bench(args))

    ci, cb, cam = res["command_idle"], res["command_while_bed_moves"], res["camera"]
    print(f"command -> visible effect (idle): p50 {ci['effect']['p50_ms']:.1f} ms, "
          f"p95 {ci['effect']['p95_ms']:.1f} ms, max {ci['effect']['max_ms']:.1f} ms "
          f"(n {ci['effect']['n']}/{ci['sent']}); ack p95 {ci['ack']['p95_ms']:.1f} ms")
    print(f"command -> visible effect (bed moving): p50 {cb['effect']['p50_ms']:.1f} ms, "
          f"p95 {cb['effect']['p95_ms']:.1f} ms (n {cb['effect']['n']}/{cb['sent']})")
    for k, v in res["run_stop"].items():
        print(f"RUN-STOP ({k}): press -> latched and stopped p50 {v['p50_ms']:.1f} ms, p95 "
              f"{v['p95_ms']:.1f} ms, max {v['max_ms']:.1f} ms; moved between the press and the "
              f"stop {v['max_motion_press_to_stop']:.4g}, after the stop "
              f"{v['max_motion_after_stop']} (of {v['moved_before_press']} moving trials)")
    print(f"camera while the setup runs ({', '.join(cam['steps_seen'])}): {cam['fps']:.1f} "
          f"frames/s; age when shown p50 {cam['age_shown']['p50_ms']:.0f} ms, p95 "
          f"{cam['age_shown']['p95_ms']:.0f} ms, max {cam['age_shown']['max_ms']:.0f} ms; "
          f"control cycle p95 {cam['control_cycle_ms']['p95_ms']:.1f} ms")
    targets = {
        "command_effect_p95_le_100ms": ci["effect"]["p95_ms"] <= 100.0
        and cb["effect"]["p95_ms"] <= 100.0,
        "run_stop_le_100ms": all(v["max_ms"] <= 100.0 for v in res["run_stop"].values()),
        "no_motion_after_run_stop": all((v["max_motion_after_stop"] or 0.0) == 0.0
                                        for v in res["run_stop"].values()),
        "camera_fps_ge_5": cam["fps"] >= 5.0,
        "frame_age_p95_le_200ms": cam["age_shown"]["p95_ms"] <= 200.0,
    }
    print("targets: " + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in targets.items()))
    if args.json:
        out = {"version": __version__, "python": platform.python_version(),
               "machine": platform.machine(), "cpus": os.cpu_count(),
               "command": "python benchmarks/bench_web.py " + " ".join(argv or sys.argv[1:]),
               "targets": targets, **res}
        write_json(args.json, out, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
