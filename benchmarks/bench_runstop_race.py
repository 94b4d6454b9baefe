"""RUN-STOP against every race the page can make (issue 21), through the WebSocket.

    python benchmarks/bench_runstop_race.py --json docs/benchmarks/runstop_race.json

The server runs in this process (:class:`~taskcentric.bedside.web.server.BackgroundServer`
on loopback, real time, no camera) on a fixed selection for feeding (what the quick
lookup chose; tests/web/conftest.py), so no lookup is built. WebSocket clients (the
``websockets`` package) play the pages:

1. **The race** (``race``): a controlling page and a watching page. Each trial the
   controller sends ``release`` and ``reset`` and waits for the reset's ack; after a
   random delay of 0-200 ms a RUN-STOP comes from the watching page (even trials) or
   from the controller itself (odd trials). Half of the trials have feeding
   paused by a RUN-STOP, so the reset resumes it (a new plan) while the
   RUN-STOP comes. 0.5 s after the RUN-STOP the system's latch is read: **lost** if
   it is not latched, **ran** if the task is running. Also the time from sending
   the RUN-STOP to the first state that shows it latched (``latch_seq`` of that press
   or later) on the page that pressed it.
2. **Latency in every state** (``latency``): RUN-STOP pressed with the system idle,
   while the bed moves (a held control), 0-50 ms after Start, and while the control
   cycle waits for the planner (the runner's ``planning`` flag, read in this
   process); the time to the state that shows it latched.
3. **The deadman** (``deadman``): the controller starts a motion (the bed's head rest,
   a step of 60 deg, or feeding's setup) and then sends nothing more; the time from
   its last message until the devices are stopped (read in this process: every
   device's ``motion`` not ``moving``), then 2 s more of silence in which nothing
   may move.
4. **Orphaned Starts** (``orphans``): the lookup takes ``--build-s`` seconds to build
   (a slow select factory); the controller presses Start, then after 0.1-1 s closes,
   goes silent, releases control, presses RUN-STOP, or presses RUN-STOP and Reset.
   The task must not start (``started``: a Start reached the system), and the page
   is told it was cancelled. A fifth kind keeps the page live: there the task must
   start (the check can fail).

Targets: 0 lost over >= 1,000 race trials; RUN-STOP shown latched p95 <= 20 ms and
max <= 100 ms in every state; a silent controller's motion stopped <= 1.0 s after its
last message; 0 orphaned starts.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import asyncio  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import random  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import load_line, machine, write_json  # noqa: E402
from taskcentric import __version__  # noqa: E402
from taskcentric.bedside.system import Selection  # noqa: E402

FEEDING = [
    {"base": {"x": 1.138816, "y": -0.906091, "theta": -6.281968}, "torso": 0.288522,
     "bed": {"height": 0.000271, "head_rest_deg": 63.305009}},
]


def fixed_factory(build_s: float = 0.0):
    """A select factory that answers every task with feeding's configurations, after
    ``build_s`` seconds (a lookup being built)."""

    def factory(task, progress):
        if build_s > 0:
            time.sleep(build_s)
        return lambda offsets: Selection(FEEDING, dict(offsets), 0.0)

    return factory


def pct(xs, q):
    return float(np.percentile(np.asarray(xs, dtype=float), q)) if xs else float("nan")


def summary(xs):
    return {"n": len(xs), "p50_ms": pct(xs, 50), "p95_ms": pct(xs, 95),
            "max_ms": float(max(xs)) if xs else float("nan")}


class Page:
    """A page over the WebSocket: hello (control or watch), the latest state, answers,
    and a heartbeat that can be silenced."""

    def __init__(self, url: str, token: str, *, watch: bool = False) -> None:
        self.url, self.token, self.watch = url, token, watch
        self.state: dict | None = None
        self.state_time = 0.0
        self.waiters: list = []
        self.answers: dict[int, tuple[float, dict]] = {}
        self.roles: list[str] = []
        self.beating = True
        self.last_sent = 0.0
        self._id = 1

    async def __aenter__(self) -> Page:
        import websockets

        self.ws = await websockets.connect(self.url, max_size=2**22)
        await self.ws.send(json.dumps({"type": "hello", "token": self.token,
                                       "watch": self.watch}))
        self.last_sent = time.monotonic()
        self.reader = asyncio.create_task(self._read())
        self.pinger = asyncio.create_task(self._ping())
        t0 = time.monotonic()
        while self.state is None:
            if time.monotonic() - t0 > 10:
                raise RuntimeError("no state from the server")
            await asyncio.sleep(0.01)
        return self

    async def __aexit__(self, *exc) -> None:
        await self.close()

    async def close(self) -> None:
        self.pinger.cancel()
        self.reader.cancel()
        await self.ws.close()

    async def _ping(self) -> None:
        while True:
            await asyncio.sleep(0.25)
            if self.beating:
                await self.send({"type": "ping", "t": 0.0})

    async def _read(self) -> None:
        try:
            async for m in self.ws:
                if isinstance(m, bytes):
                    continue
                now = time.monotonic()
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
                elif d["type"] == "role":
                    self.roles.append(d["role"])
        except Exception:  # noqa: BLE001 - the socket closed
            return

    async def send(self, msg: dict) -> tuple[int, float]:
        msg = {**msg, "id": self._id}
        self._id += 1
        t = time.monotonic()
        self.last_sent = t
        await self.ws.send(json.dumps(msg))
        return msg["id"], t

    async def answer(self, mid: int, timeout: float = 5.0) -> dict:
        t0 = time.monotonic()
        while mid not in self.answers:
            if time.monotonic() - t0 > timeout:
                raise TimeoutError(f"no answer to message {mid}")
            await asyncio.sleep(0.002)
        return self.answers[mid][1]

    async def until(self, pred, timeout: float = 5.0, since: float = 0.0) -> float:
        """When a state satisfying ``pred`` arrived (the latest, if after ``since``)."""
        if self.state is not None and self.state_time >= since and pred(self.state):
            return self.state_time
        fut = asyncio.get_running_loop().create_future()
        self.waiters.append((pred, fut))
        return await asyncio.wait_for(fut, timeout)


async def press(page: Page) -> tuple[float, int]:
    """RUN-STOP from ``page``: the time [ms] until a state shows this press latched, and
    the press's latch sequence number."""
    mid, t0 = await page.send({"type": "run_stop"})
    ack = await page.answer(mid)
    seq = int(ack["latch_seq"])
    t1 = await page.until(lambda s: s["latched"] and s["latch_seq"] >= seq, 5.0, since=t0)
    return 1e3 * (t1 - t0), seq


async def reset(page: Page) -> int:
    for _ in range(20):
        mid, _ = await page.send({"type": "reset"})
        ack = await page.answer(mid)
        if ack["type"] == "ack":
            return int(ack["latch_seq"])
        if "too many messages" not in ack.get("message", ""):
            break
        await asyncio.sleep(0.25)  # the page's rate limit: wait as a person would
    raise RuntimeError(f"reset refused: {ack}")


async def to_idle(ctrl: Page, runner, settle: float = 0.1) -> None:
    """Reset a latched RUN-STOP, undo the task, and let a cycle or two pass."""
    if runner.system.latched:
        await reset(ctrl)
    await ctrl.send({"type": "undo"})
    await asyncio.sleep(settle)


async def revive(ctrl: Page, runner, settle: float = 0.1) -> None:
    """A silenced page speaks again, then the bedside goes back to idle."""
    ctrl.beating = True
    await ctrl.send({"type": "ping", "t": 0.0})
    await asyncio.sleep(0.1)
    await to_idle(ctrl, runner, settle)


async def start_feeding(ctrl: Page, runner, timeout: float = 30.0) -> None:
    mid, _ = await ctrl.send({"type": "start", "task": "FEEDING"})
    await ctrl.answer(mid)
    t0 = time.monotonic()
    while runner.system.status != "running" and time.monotonic() - t0 < timeout:
        await asyncio.sleep(0.01)


async def race(ctrl: Page, watch: Page, runner, trials: int, rng: random.Random) -> dict:
    lost, ran, lat = [], [], []
    by = {"other": {"trials": 0, "lost": 0}, "same": {"trials": 0, "lost": 0}}
    paused_trials = 0
    await press(ctrl)
    for i in range(trials):
        stopper_name = "other" if i % 2 == 0 else "same"
        stopper = watch if stopper_name == "other" else ctrl
        want_paused = (i // 2) % 2 == 1
        s = runner.system
        if not want_paused and s.status == "paused":
            await ctrl.send({"type": "undo"})  # idle: nothing to resume
            await asyncio.sleep(0.05)
        if want_paused and s.status != "paused":
            await reset(ctrl)  # feeding from the start, then paused by the press below
            await ctrl.send({"type": "undo"})
            await asyncio.sleep(0.05)
            await start_feeding(ctrl, runner)
            await asyncio.sleep(rng.uniform(0.0, 1.0))
            await press(ctrl)
        paused = s.status == "paused"
        paused_trials += paused
        await ctrl.send({"type": "release"})
        await reset(ctrl)
        await asyncio.sleep(rng.uniform(0.0, 0.2))
        ms, _ = await press(stopper)
        lat.append(ms)
        await asyncio.sleep(0.5)
        is_lost = not s.latched
        by[stopper_name]["trials"] += 1
        by[stopper_name]["lost"] += is_lost
        if is_lost:
            lost.append(i)
            await press(ctrl)
        if s.status == "running":
            ran.append(i)
    await reset(ctrl)
    await ctrl.send({"type": "undo"})
    return {"trials": trials, "lost": len(lost), "lost_trials": lost[:50],
            "ran_after_stop": len(ran), "paused_trials": paused_trials, "by_stopper": by,
            "latch": summary(lat)}


async def latency(ctrl: Page, runner, trials: int, rng: random.Random) -> dict:
    """RUN-STOP pressed in each state; the time to the state that shows it latched."""
    xs: dict[str, list[float]] = {"idle": [], "bed_moving": [], "after_start": [],
                                  "during_planning": []}
    for _ in range(trials):
        await reset(ctrl)
        await asyncio.sleep(rng.uniform(0.05, 0.25))
        xs["idle"].append((await press(ctrl))[0])
    for i in range(trials):  # a held control, refreshed as the page does
        await reset(ctrl)
        control = "bed.head_rest.up" if i % 2 == 0 else "bed.head_rest.down"
        await ctrl.send({"type": "hold", "control": control, "size": "L"})
        await asyncio.sleep(0.15)
        await ctrl.send({"type": "hold", "control": control, "size": "L"})
        await asyncio.sleep(rng.uniform(0.0, 0.15))
        xs["bed_moving"].append((await press(ctrl))[0])
    for _ in range(trials):
        await asyncio.sleep(0.15)  # under the page's 30 messages a second
        await reset(ctrl)
        await ctrl.send({"type": "undo"})
        await asyncio.sleep(0.05)
        await ctrl.send({"type": "start", "task": "FEEDING"})
        await asyncio.sleep(rng.uniform(0.0, 0.05))
        xs["after_start"].append((await press(ctrl))[0])
    missed = 0
    for _ in range(trials):
        await asyncio.sleep(0.15)
        await reset(ctrl)
        await ctrl.send({"type": "undo"})
        await asyncio.sleep(0.05)
        await ctrl.send({"type": "start", "task": "FEEDING"})
        t0 = time.monotonic()
        while not runner.planning and time.monotonic() - t0 < 5.0:
            await asyncio.sleep(0.001)
        if not runner.planning:
            missed += 1
            await press(ctrl)
            continue
        xs["during_planning"].append((await press(ctrl))[0])
    await reset(ctrl)
    await ctrl.send({"type": "undo"})
    out = {k: summary(v) for k, v in xs.items()}
    out["during_planning"]["not_planning_when_pressed"] = missed
    out["all"] = summary([x for v in xs.values() for x in v])
    return out


async def deadman(url: str, token: str, runner, trials: int, rng: random.Random) -> dict:
    """A silent controller: time from its last message until nothing moves."""
    stop_s, moved_after, latched = [], 0, 0
    kinds = {"bed_step": 0, "task": 0}
    for i in range(trials):
        kind = "task" if i % 4 == 3 else "bed_step"
        async with Page(url, token) as ctrl:
            await asyncio.sleep(0.3)
            await to_idle(ctrl, runner)
            if kind == "bed_step":
                control = "bed.head_rest.up" if runner.world.get("bed/head_rest") < 0.6 \
                    else "bed.head_rest.down"
                await ctrl.send({"type": "step", "control": control, "size": "L"})
            else:
                await start_feeding(ctrl, runner)
                await asyncio.sleep(rng.uniform(0.5, 2.0))
            # moving now; from here on the page says nothing
            ctrl.beating = False
            await asyncio.sleep(0.3 + rng.uniform(0.0, 0.2))
            if kind == "bed_step":
                await ctrl.send({"type": "step", "control": control, "size": "L"})
            last = ctrl.last_sent
            t_stop = None
            while time.monotonic() - last < 3.0:
                if not runner.active():
                    t_stop = time.monotonic()
                    break
                await asyncio.sleep(0.002)
            if t_stop is None:
                stop_s.append(float("inf"))
                continue
            stop_s.append(t_stop - last)
            kinds[kind] += 1
            latched += runner.system.latched
            # 2 s more of silence: nothing may move or start
            w = runner.world
            before = (w.get("bed/head_rest"), w.get("base_x"), w.get("base_y"),
                      tuple(w.arm_q("left")), tuple(w.arm_q("right")))
            t1 = time.monotonic()
            while time.monotonic() - t1 < 2.0:
                if runner.active():
                    moved_after += 1
                    break
                await asyncio.sleep(0.01)
            after = (w.get("bed/head_rest"), w.get("base_x"), w.get("base_y"),
                     tuple(w.arm_q("left")), tuple(w.arm_q("right")))
            if not np.allclose(np.concatenate([np.ravel(x) for x in before]),
                               np.concatenate([np.ravel(x) for x in after]), atol=1e-9):
                moved_after += 1
            await revive(ctrl, runner)
    finite = [x for x in stop_s if x != float("inf")]
    return {"trials": trials, "kinds": kinds, "not_stopped": len(stop_s) - len(finite),
            "stopped_after_last_message_s": {
                "p50": pct(finite, 50), "p95": pct(finite, 95),
                "max": float(max(stop_s)) if stop_s else float("nan")},
            "latched": latched, "moved_or_started_while_silent_after": moved_after}


async def orphans(url: str, token: str, runner, trials: int, build_s: float,
                  rng: random.Random) -> dict:
    kinds = ("close", "silent", "release", "run_stop", "run_stop_reset", "kept")
    out = {k: {"trials": 0, "started": 0, "told": 0} for k in kinds}
    for i in range(trials * len(kinds)):
        kind = kinds[i % len(kinds)]
        with runner.lock:
            runner._selectors.clear()  # the lookup is not cached: Start waits for it
            runner.notice = ""
        async with Page(url, token) as ctrl:
            await asyncio.sleep(0.3)
            while runner.lookup.get("state") == "building":  # the previous trial's build
                await asyncio.sleep(0.05)
            await to_idle(ctrl, runner)
            n_before = _starts(runner)
            t_start = time.monotonic()
            mid, _ = await ctrl.send({"type": "start", "task": "FEEDING"})
            await ctrl.answer(mid)
            await asyncio.sleep(rng.uniform(0.1, 1.0))
            closed = False
            if kind == "close":
                await ctrl.close()
                closed = True
            elif kind == "silent":
                ctrl.beating = False
            elif kind == "release":
                await ctrl.send({"type": "release_control"})
            elif kind == "run_stop":
                await press(ctrl)
            elif kind == "run_stop_reset":
                await press(ctrl)
                await asyncio.sleep(0.1)
                await reset(ctrl)
            while time.monotonic() - t_start < build_s + 1.5:
                await asyncio.sleep(0.05)
            started = _starts(runner) > n_before
            out[kind]["trials"] += 1
            out[kind]["started"] += started
            out[kind]["told"] += "cancelled" in (runner.notice or "")
            if not closed:
                await revive(ctrl, runner, settle=0.2)
                await ctrl.close()
            await asyncio.sleep(0.2)
    orphaned = sum(v["started"] for k, v in out.items() if k != "kept")
    return {"by_kind": out, "orphaned": orphaned, "build_s": build_s}


def _starts(runner) -> int:
    return sum(1 for e in runner.system.trace.events
               if e["kind"] == "user" and e.get("command") == "start")


def _save_partial(args, res: dict) -> None:
    """The phases finished so far, so that a later phase's failure loses none of them."""
    if args.json:
        write_json(args.json + ".partial", {"partial": True, **res}, allow_nan=True)


async def bench(args) -> dict:
    from taskcentric.bedside.web.runner import BedsideRunner
    from taskcentric.bedside.web.server import BackgroundServer

    rng = random.Random(args.seed)
    res: dict = {}
    phases = set(args.phases.split(","))
    runner = BedsideRunner("bed", "mannequin", select_factory=fixed_factory(), camera_fps=0)
    with BackgroundServer(runner) as srv:
        async with Page(srv.ws_url, srv.token) as ctrl, \
                Page(srv.ws_url, srv.token, watch=True) as watch:
            await asyncio.sleep(0.5)
            if "race" in phases:
                t = time.monotonic()
                res["race"] = await race(ctrl, watch, runner, args.trials, rng)
                res["race"]["seconds"] = time.monotonic() - t
                print(f"race: {res['race']['lost']} lost of {args.trials}", flush=True)
                _save_partial(args, res)
            if "latency" in phases:
                res["latency"] = await latency(ctrl, runner, args.latency_trials, rng)
                print("latency done", flush=True)
                _save_partial(args, res)
        if "deadman" in phases:
            res["deadman"] = await deadman(srv.ws_url, srv.token, runner, args.deadman_trials,
                                           rng)
            print("deadman done", flush=True)
            _save_partial(args, res)
    if "orphans" in phases:
        runner = BedsideRunner("bed", "mannequin", select_factory=fixed_factory(args.build_s),
                               camera_fps=0)
        with BackgroundServer(runner) as srv:
            res["orphans"] = await orphans(srv.ws_url, srv.token, runner,
                                           args.orphan_trials, args.build_s, rng)
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=1000, help="race trials")
    ap.add_argument("--latency-trials", type=int, default=40, help="presses per state")
    ap.add_argument("--deadman-trials", type=int, default=20)
    ap.add_argument("--orphan-trials", type=int, default=8, help="trials per kind")
    ap.add_argument("--build-s", type=float, default=3.0,
                    help="seconds the slow lookup takes to build (orphans)")
    ap.add_argument("--phases", default="race,latency,deadman,orphans")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()
    t0 = time.monotonic()
    res = asyncio.run(bench(args))
    res = report(res)
    print(load_line(load0))
    if args.json:
        record = {"benchmark": "runstop_race", "version": __version__,
                  "python": platform.python_version(), "seed": args.seed,
                  "command": "python benchmarks/bench_runstop_race.py " + " ".join(
                      sys.argv[1:] if argv is None else argv),
                  "seconds": time.monotonic() - t0, **machine(load0), **res}
        write_json(args.json, record, allow_nan=True)
        Path(args.json + ".partial").unlink(missing_ok=True)
    return 0 if res["targets_met"] else 1


def report(res: dict) -> dict:
    """Print the figures and add the flat fields and the targets."""
    targets = {}
    if "race" in res:
        r = res["race"]
        res["trials"], res["lost"] = r["trials"], r["lost"]
        res["p95_latch_ms"], res["max_latch_ms"] = r["latch"]["p95_ms"], r["latch"]["max_ms"]
        print(f"race: {r['lost']} lost of {r['trials']} trials (other page "
              f"{r['by_stopper']['other']['lost']}/{r['by_stopper']['other']['trials']}, same "
              f"page {r['by_stopper']['same']['lost']}/{r['by_stopper']['same']['trials']}; "
              f"{r['paused_trials']} with a paused task, {r['ran_after_stop']} running after "
              f"the stop); latched p95 {r['latch']['p95_ms']:.1f} ms, max "
              f"{r['latch']['max_ms']:.1f} ms")
        targets["race_0_lost"] = r["lost"] == 0 and r["ran_after_stop"] == 0
    if "latency" in res:
        lat = res["latency"]
        for k, v in lat.items():
            print(f"RUN-STOP latched ({k}): p50 {v['p50_ms']:.1f} ms, p95 {v['p95_ms']:.1f} ms, "
                  f"max {v['max_ms']:.1f} ms (n {v['n']})")
        worst_p95 = max(v["p95_ms"] for v in lat.values())
        worst_max = max(v["max_ms"] for v in lat.values())
        if "race" in res:
            worst_p95 = max(worst_p95, res["race"]["latch"]["p95_ms"])
            worst_max = max(worst_max, res["race"]["latch"]["max_ms"])
        res["p95_latch_ms"], res["max_latch_ms"] = worst_p95, worst_max
        targets["latch_p95_le_20ms"] = worst_p95 <= 20.0
        targets["latch_max_le_100ms"] = worst_max <= 100.0
    if "deadman" in res:
        d = res["deadman"]
        s = d["stopped_after_last_message_s"]
        print(f"deadman: stopped {s['p50']:.3f} s (p50), {s['p95']:.3f} s (p95), "
              f"{s['max']:.3f} s (max) after the last message over {d['trials']} trials "
              f"({d['not_stopped']} not stopped, {d['latched']} latched); moved or started "
              f"while silent afterwards: {d['moved_or_started_while_silent_after']}")
        targets["deadman_le_1s"] = s["max"] <= 1.0 and d["not_stopped"] == 0 \
            and d["moved_or_started_while_silent_after"] == 0
    if "orphans" in res:
        o = res["orphans"]
        parts = ", ".join(f"{k} {v['started']}/{v['trials']} started, {v['told']} told"
                          for k, v in o["by_kind"].items())
        print(f"orphaned starts: {o['orphaned']} ({parts})")
        kept = o["by_kind"]["kept"]
        targets["orphans_0"] = o["orphaned"] == 0 and kept["started"] == kept["trials"]
    for k, v in targets.items():
        print(f"  {k}: {'met' if v else 'NOT met'}")
    res["targets"] = targets
    res["targets_met"] = all(targets.values())
    return res


if __name__ == "__main__":
    sys.exit(main())
