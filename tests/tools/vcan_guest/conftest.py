"""Fixtures for the tests that run on the buses `owmr vcan` gives them."""

import os

import pytest


@pytest.fixture(scope="session")
def channels():
    """The runner's interface names; the tests need two."""
    names = [n for n in os.environ.get("OWMR_CAN_CHANNELS", "").split(",") if n]
    if len(names) < 2:
        pytest.skip("needs two buses: run inside `owmr vcan --buses 2 -- ...`")
    return names
