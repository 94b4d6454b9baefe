"""Screenshots of the bedside page in its main states, into docs/web/.

    python scripts/web_screenshots.py [--out docs/web] [--speed 4]

Runs the simulated bedside (feeding, TOC's quick lookup: built on first use and
cached) behind the page's server on loopback, drives Debian's Chromium with
Playwright through a task, and writes one PNG per state: the start, the
system asking before the bed moves, RUN-STOP latched during the bed's motion,
the user's turn with the hand controls, a blocked hand button, and the bed's
controls. Simulated time runs ``--speed`` times faster than the wall clock so
that the setup takes seconds; the page looks the same.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from taskcentric.bedside.web.runner import BedsideRunner  # noqa: E402
from taskcentric.bedside.web.server import BackgroundServer  # noqa: E402


def until(fn, timeout=60.0, what="the page"):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if fn():
            return
        time.sleep(0.05)
    raise SystemExit(f"timed out waiting for {what}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/web", help="folder for the PNGs")
    ap.add_argument("--speed", type=float, default=4.0)
    ap.add_argument("--chromium", default=shutil.which("chromium") or "/usr/bin/chromium")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runner = BedsideRunner("bed", "mannequin", budget="quick", speed=args.speed)
    with BackgroundServer(runner) as srv, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=args.chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(srv.url)
        state = lambda: page.evaluate("window.tc.state")  # noqa: E731
        until(lambda: page.evaluate("window.tc.state && window.tc.stats.frames > 5"))

        def shot(name: str) -> None:
            time.sleep(0.4)  # a frame or two more
            page.evaluate("window.scrollTo(0, 0)")  # the sticky header at the top
            page.screenshot(path=str(out / f"{name}.png"), full_page=True)
            print(out / f"{name}.png")

        shot("1_start")
        page.click("#tasks button:has-text('Feed')")
        page.click("#start")
        page.wait_for_selector("#question:not([hidden])", timeout=600_000)
        shot("2_confirm_bed_motion")
        page.click("#yes")
        until(lambda: state()["bed"]["head_rest_deg"] > 25, what="the bed to rise")
        page.click("#runstop")
        page.wait_for_selector("#reset:not([hidden])")
        shot("3_run_stop_latched")
        page.click("#reset")
        page.wait_for_selector("#question:not([hidden])", timeout=60_000)
        page.click("#yes")
        until(lambda: state()["step"] == "do_task", timeout=300, what="the user's step")
        page.click("#modes button[data-mode='look']")
        page.click("#pad button[data-control='look.hand_left']")
        time.sleep(3.0 / args.speed + 1.0)  # the head turns to the hand
        page.click("#modes button[data-mode='left_hand']")
        page.click("#sizes button[data-size='S']")
        page.click("#pad button[data-control='hand.left.left']")
        time.sleep(1.0)
        shot("4_your_turn_hand")
        page.click("#pad button[data-control='hand.left.up']")
        page.wait_for_selector("#pad button.blocked", timeout=5_000)
        shot("5_blocked_joint_limit")
        page.click("#modes button[data-mode='bed']")
        shot("6_bed_mode")
        browser.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
