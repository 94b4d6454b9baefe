"""Every file format's fields fuzzed, through its loader and through a command that reads it.

See ``fuzz_file_cases`` for the mutations and the rules that make a mutated
file invalid, valid or of no claim.
"""

from __future__ import annotations

import pytest
from fuzz_file_cases import FORMATS, field_cases, whole_file_case, whole_file_ids
from fuzz_harness import check
from fuzz_settings import fuzz_settings
from hypothesis import given


@pytest.mark.parametrize("via", ["load", "via_cli"])
@pytest.mark.parametrize("fmt", FORMATS)
def test_field_mutations(fmt, via, fx, fuzz_ws):
    @fuzz_settings()
    @given(case=field_cases(fmt, fx, via_cli=via == "via_cli"))
    def run(case):
        v = check(case, fuzz_ws)
        assert v.ok, v.report()

    run()


@pytest.mark.parametrize("via", ["load", "via_cli"])
@pytest.mark.parametrize("fmt", FORMATS)
def test_whole_file_mutations(fmt, via, fx, fuzz_ws):
    """Bombs, deep nesting, 50 MB, non-UTF-8, duplicated keys, empty files...: every one."""
    failures = []
    for f, note in whole_file_ids(fx):
        if f != fmt:
            continue
        v = check(whole_file_case(fx, f, note, via_cli=via == "via_cli"), fuzz_ws)
        if not v.ok:
            failures.append(v.report())
    assert not failures, "\n".join(failures)
