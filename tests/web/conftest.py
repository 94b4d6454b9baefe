"""Fixtures of the web tests: a runner on a fixed selection, a live server, Chromium.

The runs use a fixed selection instead of a TOC lookup (building one takes a
while): what ``taskcentric toc optimize --task feeding --env bed --budget quick``
chose for the person centred on the bed (as tests/bedside/test_system.py).
The browser is Debian's Chromium (``scripts/install-system-deps.sh`` installs
it; Playwright's own browser download is not used), found at
``$TASKCENTRIC_CHROMIUM`` or on the PATH.
"""

from __future__ import annotations

import os
import shutil

import pytest

pytest.importorskip("fastapi", reason="the web extra: pip install -e '.[dev]'")

from taskcentric.bedside.system import Selection  # noqa: E402

FEEDING = [
    {"base": {"x": 1.138816, "y": -0.906091, "theta": -6.281968}, "torso": 0.288522,
     "bed": {"height": 0.000271, "head_rest_deg": 63.305009}},
]


def fixed_factory(configs=FEEDING):
    """A select factory that answers every task with ``configs`` at once."""
    return lambda task, progress: (lambda offsets: Selection(configs, dict(offsets), 0.0))


def make_runner(**kw):
    from taskcentric.bedside.web.runner import BedsideRunner

    kw.setdefault("select_factory", fixed_factory())
    kw.setdefault("camera_fps", 0)
    return BedsideRunner("bed", "mannequin", **kw)


def chromium_path() -> str | None:
    for p in (os.environ.get("TASKCENTRIC_CHROMIUM"), shutil.which("chromium"),
              shutil.which("chromium-browser"), "/usr/bin/chromium"):
        if p and os.path.exists(p):
            return p
    return None


@pytest.fixture(scope="session")
def browser():
    """Headless Debian Chromium under Playwright (skipped only if it is not installed)."""
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright: pip install -e '.[dev]'")
    path = chromium_path()
    if path is None:
        pytest.skip("Chromium is not installed: run 'bash scripts/install-system-deps.sh' "
                    "(apt-get install chromium) or set TASKCENTRIC_CHROMIUM")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=path, headless=True,
                              args=["--no-sandbox", "--disable-gpu",
                                    "--disable-dev-shm-usage"])
        yield b
        b.close()
