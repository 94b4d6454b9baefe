"""Fixtures of the fuzz suite: a workspace, valid files to mutate, the work seams.

``TASKCENTRIC_FUZZ_EXAMPLES`` sets the examples per hypothesis test (default: a
quick run for CI); ``benchmarks/bench_fuzz.py`` runs the full count.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from fuzz_fixtures import Fixtures, make_fixtures  # noqa: E402
from fuzz_harness import Workspace, work_seams  # noqa: E402


@pytest.fixture(scope="session")
def fuzz_ws(tmp_path_factory: pytest.TempPathFactory) -> Workspace:
    return Workspace(tmp_path_factory.mktemp("fuzz"))


@pytest.fixture(scope="session")
def fx(fuzz_ws: Workspace) -> Fixtures:
    return make_fixtures(fuzz_ws)


@pytest.fixture(scope="module", autouse=True)
def _seams():
    """The expensive parts raise ReachedWork while a fuzz module runs (restored after)."""
    with work_seams() as reached:
        yield reached
