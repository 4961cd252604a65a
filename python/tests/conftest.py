"""Shared runs: simulated once per session (tiny: tens of seconds of driving)."""

import pytest

import odocab


@pytest.fixture(scope="session")
def circles():
    # circles50 on the Cycab, R's exact truth at every frame.
    return odocab.simulate("circles50", seed=3)
