"""Errors raised in worker processes reach the caller whole (pickled and rebuilt)."""

from __future__ import annotations

import pickle

import pytest

from taskcentric.bedside import planning as P
from taskcentric.errors import (
    InvalidInputError,
    ModelFileError,
    OutputError,
    TaskcentricError,
    UnknownNameError,
)


@pytest.mark.parametrize("err", [
    ModelFileError("people/me.yaml", "not a mapping"),
    UnknownNameError("participant", "partcipant0", ("participant0", "participant1")),
    InvalidInputError("--trials", -1, "a whole number from 1 to 200"),
    OutputError("/out", "no space left"),
    P.NoPlanError("feeding", "autobed", P.INITIAL_STATE, proven=True),
    TaskcentricError("plain message"),
])
def test_errors_survive_pickling(err):
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err)
    assert str(back) == str(err) and back.args == err.args
    assert vars(back) == vars(err)


def test_an_os_error_subclass_keeps_its_message():
    err = P.PlannerTimeoutError("feeding", "autobed", 1e-4)
    assert isinstance(err, TimeoutError) and "within 0.0001 s" in str(err)
    assert str(pickle.loads(pickle.dumps(err))) == str(err)
