"""Every subcommand's flags fuzzed: a clean one-line error or success, never a traceback.

See ``fuzz_harness`` for how a run is classified and ``fuzz_cli_cases`` for how
the command lines are drawn and what is invalid by construction.
"""

from __future__ import annotations

from functools import cache

import pytest
from fuzz_cli_cases import cli_strategies
from fuzz_harness import check
from fuzz_settings import fuzz_settings
from hypothesis import given

SUITES = ("cli:fk", "cli:ik", "cli:tasks_show", "cli:tasks_list", "cli:rooms_list",
          "cli:scene_info", "cli:scene_render", "cli:toc_optimize", "cli:toc_evaluate",
          "cli:toc_compare", "cli:toc_build", "cli:toc_query", "cli:reproduce_chapter2",
          "cli:global")


@cache
def _strategies(fx):
    return cli_strategies(fx)


def test_every_command_is_fuzzed(fx):
    assert set(_strategies(fx)) == set(SUITES)


@pytest.mark.parametrize("suite", SUITES)
def test_command_line(suite, fx, fuzz_ws):
    @fuzz_settings()
    @given(case=_strategies(fx)[suite])
    def run(case):
        v = check(case, fuzz_ws)
        assert v.ok, v.report()

    run()
