import os

import pytest
from hypothesis import settings

# CI draws the same random vehicles every run, so a red build always means a
# change of code; on a developer's machine hypothesis explores new ones.
settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(scope="session")
def reference():
    """The packaged reference vehicle (the paper's car)."""
    from cvtsim.io.vehiclefile import reference_vehicle

    return reference_vehicle()


@pytest.fixture
def umask_027():
    """Run under umask 027 (the group may read, others nothing), restored after."""
    old = os.umask(0o027)
    try:
        yield 0o027
    finally:
        os.umask(old)
