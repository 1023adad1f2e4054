"""Shared fixtures."""

import pytest

from apfnav.control import jit


@pytest.fixture(params=["numpy", "jit"])
def kernel_backend(request):
    """Run a test with the numpy code and with the compiled kernels (apfnav.control.jit)."""
    if request.param == "jit":
        pytest.importorskip("numba")
    jit.set_enabled(request.param == "jit")
    yield request.param
    jit.set_enabled(None)
