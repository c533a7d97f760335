import os

import pytest

from planner_refs import LIB


@pytest.fixture(scope="session")
def planner():
    from owmr.plan import GridPlanner

    if not os.path.isfile(LIB):
        pytest.fail(f"{LIB} is not built: run `make planner`")
    gp = GridPlanner(LIB)
    yield gp
    gp.close()
