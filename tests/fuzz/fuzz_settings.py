"""The hypothesis settings every fuzz test uses (seeded, no database, no deadline)."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, Phase, settings

QUICK_EXAMPLES = 30  # per hypothesis test in CI; the benchmark runs the full count


def fuzz_settings(n: int | None = None, *, shrink: bool = True) -> settings:
    n = n if n is not None else int(os.environ.get("TASKCENTRIC_FUZZ_EXAMPLES", QUICK_EXAMPLES))
    phases = [Phase.explicit, Phase.generate] + ([Phase.shrink] if shrink else [])
    return settings(
        max_examples=n, deadline=None, database=None, derandomize=True, phases=phases,
        suppress_health_check=list(HealthCheck), print_blob=False,
    )
