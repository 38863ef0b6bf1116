"""wmm.model.lapack: scipy's own LAPACK wrappers, the same objects as scipy.linalg.lapack's."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from wmm.model.lapack import ROUTINES, lapack


def test_the_routines_are_scipys_own():
    import scipy.linalg.lapack as scipy_lapack

    for name in ROUTINES:
        assert getattr(lapack, name) is getattr(scipy_lapack, name), name


def test_a_solve_and_an_svd():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(4, 4))
    b = rng.normal(size=4)
    _, _, x, info = lapack.dgesv(A, b)
    assert info == 0 and np.allclose(A @ x, b, atol=1e-12)
    _, s, _, info = lapack.dgesdd(A, compute_uv=0)
    assert info == 0 and np.allclose(s, np.linalg.svd(A, compute_uv=False), rtol=1e-12)


def test_importing_wmm_does_not_import_scipy_linalg():
    """The point of the module: ``scipy.linalg`` (0.2-0.3 s) is not imported by the model,
    the controller or the GA; a later ``import scipy.linalg`` reuses the loaded wrappers."""
    code = (
        "import sys, wmm.model, wmm.control, wmm.redundancy, wmm.sim; "
        "print('scipy.linalg' in sys.modules); "
        "from wmm.model.lapack import lapack; import scipy.linalg.lapack as L; "
        "print(L.dposv is lapack.dposv)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == ["False", "True"]
