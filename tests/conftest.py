import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

REFERENCE = Path(__file__).resolve().parents[1].parent / "shared" / "reference"


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    if not REFERENCE.is_dir():
        pytest.skip("../shared/reference is not present (a user's fresh clone has none)")
    return REFERENCE


def pytest_collection_modifyitems(config, items):
    """The web tests run a server and a simulation in real time: ``realtime`` (``make test``
    runs them alone, after the parallel part)."""
    web = Path(__file__).parent / "web"
    for item in items:
        if web in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.realtime)
