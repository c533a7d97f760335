"""Fixtures for the tests that run on the buses `owmr vcan` gives them."""

import os

import pytest

from owmr import vcan_native


@pytest.fixture(scope="session")
def channels():
    """The runner's interface names; the tests need two."""
    names = [n for n in os.environ.get("OWMR_CAN_CHANNELS", "").split(",") if n]
    if len(names) < 2:
        pytest.skip("needs two buses: run inside `owmr vcan --buses 2 -- ...`")
    return names


@pytest.fixture(scope="module")
def native_possible(channels):
    """Skips a module of native-path tests where this kernel cannot make vcan interfaces."""
    reason = vcan_native.unavailable_reason([], 1)
    if reason:
        pytest.skip(f"the native path cannot run here: {reason}")
