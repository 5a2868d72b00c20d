import os

# The suite runs two processes on two cores (pytest -n 2), each with short runs side by
# side: sleeping OpenMP workers suit that best (see sphkit.contract.jit.WAIT_POLICY). Set before
# numba starts its threads; subprocesses the tests start inherit it.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# Every simulation and rate probe of the suite runs its loops on one thread (a case below
# sphkit.contract.jit.PARALLEL_FROM_PAIRS listed pairs does so anyway), so the suite compiles the
# serial version of each loop and not also the parallel one: numba's compilation is most
# of the suite's time, and a parallel loop takes about twice a serial one's. The parallel
# versions are checked against the serial ones where a test asks for them explicitly
# (tests/test_pairloop.py, tests/test_neighbours.py); two workers share the two cores.
os.environ.setdefault("SPHKIT_PARALLEL_FROM_PAIRS", str(2**62))

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow], print_blob=True
)
settings.register_profile("dev", deadline=None, max_examples=20, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("thorough", deadline=None, max_examples=500, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def registry():
    import sphkit

    return sphkit.build_registry()
