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
