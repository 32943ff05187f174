import pytest
from report_synthetic import make_mission, make_plan, make_trace


@pytest.fixture(scope="module")
def synthetic():
    return make_mission(), make_plan(), make_trace()
