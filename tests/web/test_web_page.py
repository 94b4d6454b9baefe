"""The page in a real browser (Playwright driving Debian's Chromium).

One server for the module, in simulated time running :data:`SPEED` times faster
than the wall clock (the autonomous setup takes 46 s of simulated time), with
the head camera at 10 frames a second.
"""

from __future__ import annotations

import math
import time

import pytest

from conftest import make_runner
from taskcentric.bedside.devices import Motion

SPEED = 4.0
SERIOUS = ("serious", "critical")


@pytest.fixture(scope="module")
def served():
    from taskcentric.bedside.web.server import BackgroundServer

    runner = make_runner(camera_fps=10, speed=SPEED)
    with BackgroundServer(runner) as srv:
        yield srv


@pytest.fixture
def page(browser, served):
    ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
    pg = ctx.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(served.url)
    # polled from here: the page's CSP forbids the eval that wait_for_function uses
    until(lambda: pg.evaluate("window.tc && window.tc.connected && window.tc.state !== null"),
          what="the page to connect")
    yield pg
    assert errors == []
    ctx.close()
    time.sleep(0.3)  # the page's leaving is handled (it may latch RUN-STOP)
    r = served.runner
    with r.lock:
        r.system.command("undo")
        r.system.command("reset")
    until(lambda: not r.system.inbox, what="the system to take the undo")


def until(fn, timeout=20.0, what="the condition"):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = fn()
        if v:
            return v
        time.sleep(0.05)
    text = what() if callable(what) else what
    raise AssertionError(f"timed out after {timeout:g} s waiting for {text}")


def why_stalled(r) -> str:
    """What the system was doing when a wait timed out: status, latch, the connection's
    note and its last safety, user and message events (a stall is then diagnosable)."""
    s = r.system
    events = [e for e in s.trace.events if e["kind"] in ("safety", "user", "message", "plan")]
    return (f"status {s.status}, latched {s.latched}, step "
            f"{None if s.current is None else s.current.name}, connection note "
            f"{r.connection_note!r}, notice {r.notice!r}; last events: {events[-12:]}")


def state(pg):
    return pg.evaluate("window.tc.state")


def axe_serious(pg):
    from axe_playwright_python.sync_playwright import Axe

    tags = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa", "wcag22aa", "best-practice"]
    res = Axe().run(pg, options={"runOnly": {"type": "tag", "values": tags}})
    return [(v["id"], v["impact"], [n["target"] for n in v["nodes"]][:3])
            for v in res.response["violations"] if v["impact"] in SERIOUS]


def small_targets(pg):
    return pg.evaluate("""() => [...document.querySelectorAll('button')]
        .filter(b => b.offsetParent !== null)
        .map(b => [b.textContent.trim(), b.getBoundingClientRect()])
        .filter(([, r]) => r.width < 44 || r.height < 44).map(([t]) => t)""")


def test_the_camera_streams_fresh_frames(page):
    # the camera's process starts with the server: wait for its first frames, then count
    until(lambda: page.evaluate("window.tc.stats.frames") >= 5, what="the first frames")
    n0, t0 = page.evaluate("window.tc.stats.frames"), time.monotonic()
    time.sleep(3.0)
    stats = page.evaluate("window.tc.stats")
    fps = (stats["frames"] - n0) / (time.monotonic() - t0)
    assert fps >= 5.0, stats
    assert stats["lastAgeMs"] is not None and stats["lastAgeMs"] < 500, stats
    assert "frames/s" in page.inner_text("#camstats")


def test_a_page_without_the_token_can_move_nothing(browser, served):
    r = served.runner
    before = len(r.system.trace.events)
    ctx = browser.new_context()
    pg = ctx.new_page()
    for url in (served.base + "/", served.base + "/?token=not-the-token"):
        pg.goto(url)
        pg.wait_for_selector("#alert:not([hidden])")
        assert "token" in pg.inner_text("#alert")
        assert pg.locator("#pad button").count() == 0  # no controls without the server
        pg.keyboard.press("Escape")  # not even RUN-STOP reaches the robot
        pg.click("#start")
        pg.keyboard.press("ArrowUp")
    ctx.close()
    time.sleep(0.3)
    new = r.system.trace.events[before:]
    assert [e for e in new if e["kind"] in ("user", "safety")] == []
    assert not r.system.latched


def test_a_task_from_start_to_the_users_step(page, served):
    r = served.runner
    page.click("#tasks button:has-text('Feed')")
    assert page.get_attribute("#tasks button:has-text('Feed')", "aria-pressed") == "true"
    page.click("#start")
    # the plan appears, the robot sets itself up, and the system asks before the bed moves
    page.wait_for_selector("#plan li[data-step]")
    page.wait_for_selector("#question:not([hidden])", timeout=60_000)
    assert "bed will move" in page.inner_text("#question-text").lower()
    assert "your answer" in page.inner_text("#waiting")
    assert page.get_attribute("#modes button[data-mode='spine']", "aria-pressed") == "true"
    assert axe_serious(page) == []
    page.click("#yes")
    until(lambda: state(page)["bed"]["motion"] == "moving"
          and r.world.get("bed/head_rest") > math.radians(4), timeout=60,
          what="the bed to move")

    # RUN-STOP during the bed's motion: everything stops within one control cycle
    page.click("#runstop")
    page.wait_for_selector("#reset:not([hidden])")
    with r.lock:
        bed_q = r.world.get("bed/head_rest")
        pose = r.system.robot.base.state.pose
        motions = [r.devices.bed.state.motion, r.system.robot.base.state.motion,
                   *(a.state.motion for a in r.system.robot.arms.values())]
    assert r.system.latched and Motion.MOVING not in motions
    time.sleep(1.0)
    assert r.world.get("bed/head_rest") == pytest.approx(bed_q, abs=1e-9)
    assert r.system.robot.base.state.pose == pytest.approx(pose, abs=1e-9)
    assert page.is_visible("#halted") and "latched" in page.inner_text("#runstop")
    assert state(page)["status"] == "paused"
    assert axe_serious(page) == []
    # a manual command is refused while latched
    page.click("#modes button[data-mode='bed']")
    page.click("#pad button[data-control='bed.height.up']")
    page.wait_for_selector("#alert:not([hidden])")
    assert "RUN-STOP is latched" in page.inner_text("#alert")

    # an explicit reset, then the system goes on from what it senses
    page.click("#reset")
    until(lambda: not state(page)["latched"], what="the reset")
    page.wait_for_selector("#question:not([hidden])", timeout=60_000)
    page.click("#yes")
    until(lambda: state(page)["step"] == "do_task", timeout=120,
          what=lambda: f"the user's step ({why_stalled(r)})")
    now = page.inner_text("#plan li.now")
    assert "Your turn" in now and "now" in now
    assert "Your turn" in page.inner_text("#help")
    assert "Done" in page.inner_text("#waiting")
    assert page.get_attribute("#modes button[data-mode='left_hand']", "aria-pressed") == "true"
    assert axe_serious(page) == []

    # the user moves the hand by steps: the simulated gripper moves
    arm = r.system.robot.arms["left"]
    p0 = arm.state.world_T_tool[:3, 3].copy()
    y0 = state(page)["devices"]["arms"]["left"]["in_base"][1]
    page.click("#sizes button[data-size='S']")
    page.click("#pad button[data-control='hand.left.left']")
    until(lambda: state(page)["devices"]["arms"]["left"]["in_base"][1] > y0 + 0.035,
          what="the hand to move 4 cm left")
    assert float(((arm.state.world_T_tool[:3, 3] - p0) ** 2).sum() ** 0.5) == pytest.approx(
        0.04, abs=0.005)
    page.click("#done")
    until(lambda: state(page)["status"] == "done", what="the task to end")
    assert "Task completed" in page.inner_text("#plan") or "done" in page.inner_text("#plan")


def test_keys_step_and_hold_and_leaving_a_button_stops(page, served):
    r = served.runner
    torso = r.system.robot.torso
    page.keyboard.press("2")
    assert page.get_attribute("#modes button[data-mode='spine']", "aria-pressed") == "true"
    page.keyboard.press("7")  # XS: 1.5 cm
    h0 = torso.state.position[0]
    page.keyboard.press("ArrowUp")  # a short press: one step, on release
    until(lambda: torso.state.position[0] > h0 + 0.013, what="a 1.5 cm spine step")
    until(lambda: torso.state.motion != Motion.MOVING, what="the step's end")
    h1 = torso.state.position[0]
    assert h1 == pytest.approx(h0 + 0.015, abs=0.003)
    # a long press holds until the key is released
    page.keyboard.down("ArrowUp")
    time.sleep(1.5)
    page.keyboard.up("ArrowUp")
    h2 = torso.state.position[0]
    assert h2 > h1 + 0.01
    time.sleep(0.5)
    assert torso.state.position[0] == pytest.approx(h2, abs=0.004)
    # press and hold with the pointer, then leave the button: the motion stops
    b = page.locator("#pad button[data-control='spine.down']")
    b.hover()
    page.mouse.down()
    until(lambda: r.teleop.status()["active"] == "spine.down", what="the hold")
    until(lambda: "moving" in b.inner_text(), timeout=2.0, what="the button to say moving")
    time.sleep(0.5)
    page.mouse.move(5, 5)  # away from the button
    until(lambda: r.teleop.status()["active"] is None, timeout=1.0, what="leaving to stop")
    h3 = torso.state.position[0]
    time.sleep(0.5)
    assert torso.state.position[0] == pytest.approx(h3, abs=0.004) and h3 < h2
    page.mouse.up()
    # Escape is RUN-STOP, R resets it
    page.keyboard.press("Escape")
    until(lambda: r.system.latched, timeout=2.0, what="RUN-STOP by key")
    page.keyboard.press("r")
    until(lambda: not r.system.latched, timeout=2.0, what="the reset by key")


def test_every_mode_is_accessible_and_targets_are_large(page):
    for mode in ("look", "spine", "left_hand", "right_hand", "drive", "bed"):
        page.click(f"#modes button[data-mode='{mode}']")
        assert small_targets(page) == [], mode
        assert axe_serious(page) == [], mode
    # a dwell click: resting on a button presses it once
    page.click("#dwell")
    assert "1 s" in page.inner_text("#dwell")
    page.hover("#modes button[data-mode='look']")
    time.sleep(1.4)
    assert page.get_attribute("#modes button[data-mode='look']", "aria-pressed") == "true"


def test_a_click_on_the_view_looks_there(page, served):
    head = served.runner.system.robot.head
    pan0 = head.state.position[0]
    box = page.locator("#camera").bounding_box()
    page.mouse.click(box["x"] + 0.9 * box["width"], box["y"] + 0.5 * box["height"])
    # right of the centre: the head pans right (negative pan), by about 20 deg
    until(lambda: head.state.position[0] < pan0 - math.radians(15), timeout=5.0,
          what="the head to turn toward the click")
    page.keyboard.press(";")  # now a click drives toward the floor point
    assert page.get_attribute("#click-drive", "aria-pressed") == "true"
