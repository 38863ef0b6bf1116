"""LAPACK for wmm: scipy's own wrappers, without the import of the rest of ``scipy.linalg``.

wmm calls six LAPACK routines directly (``dgesdd``, ``dgesv``, ``dgetrs``, ``dposv``,
``dpotrf``, ``dpotrs``): the SVD of the manipulability measure, the solves of the model,
the controller and the damped least squares, whose last bits the stored scenario results
pin (docs/model.md). They are scipy's f2py wrappers in ``scipy.linalg._flapack``, which
``scipy.linalg.lapack`` re-exports unchanged. Importing ``scipy.linalg`` costs 0.2-0.3 s
of a process on the development machine (its array-API layer clones numpy's namespace,
which imports ``numpy.f2py`` and ``numpy.testing``; issue 13, docs/performance.md), for
what a run does not use. :data:`lapack` is the extension module itself, loaded from
scipy's folder under its own name (6 ms), so that a later ``import scipy.linalg`` finds
and reuses it: **the same function objects** as ``scipy.linalg.lapack``'s
(``tests/model/test_lapack.py``). Where that cannot be done (another layout of scipy),
:data:`lapack` is ``scipy.linalg.lapack``.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

__all__ = ["ROUTINES", "lapack"]

#: The routines wmm calls, all of them in ``scipy.linalg._flapack``.
ROUTINES = ("dgesdd", "dgesv", "dgetrs", "dposv", "dpotrf", "dpotrs")
_NAME = "scipy.linalg._flapack"


def _extension() -> ModuleType | None:
    """``scipy.linalg._flapack`` loaded without its package's ``__init__``, or None."""
    if _NAME in sys.modules:
        return sys.modules[_NAME]
    import scipy  # its own set-up first (on Windows it loads the bundled OpenBLAS)

    folder = Path(scipy.__file__).parent / "linalg"
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = folder / f"_flapack{suffix}"
        if path.is_file():
            break
    else:
        return None
    spec = importlib.util.spec_from_file_location(_NAME, path)
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    sys.modules[_NAME] = module
    try:
        spec.loader.exec_module(module)
    except Exception:  # any failure: the package's own import below
        del sys.modules[_NAME]
        return None
    return module


def _load() -> ModuleType:
    if "scipy.linalg.lapack" not in sys.modules:
        module = _extension()
        if module is not None and all(hasattr(module, name) for name in ROUTINES):
            return module
    from scipy.linalg import lapack as module

    return module


#: The module whose attributes are the LAPACK routines (module docstring).
lapack: ModuleType = _load()
