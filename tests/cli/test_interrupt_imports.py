"""A Ctrl-C while wmm imports a compiled module whose initialisation runs Python code
(trimesh's manifold3d, a nanobind module, under yourdfpy) waits until the import is over:
raised inside it, nanobind aborts the process (SIGABRT, "Critical nanobind error")."""

from __future__ import annotations

import subprocess
import sys
import textwrap

CHILD = textwrap.dedent(
    """
    import os, signal, sys
    from wmm.interrupt import latch

    latch.install()

    class SignalWhenImported:
        # a SIGINT at the moment manifold3d starts to be imported: deterministic, where a
        # Ctrl-C from outside lands at any time
        def find_spec(self, name, path=None, target=None):
            if name == "manifold3d":
                os.kill(os.getpid(), signal.SIGINT)
            return None

    sys.meta_path.insert(0, SignalWhenImported())
    try:
        import wmm.model.urdf_info
    except KeyboardInterrupt:
        print("interrupted after the import:", "yourdfpy" in sys.modules, "manifold3d" in sys.modules)
        sys.exit(0)
    print("not interrupted")
    """
)


def test_a_ctrl_c_during_a_compiled_import_waits_for_its_end():
    proc = subprocess.run(
        [sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=120, check=False
    )
    assert proc.returncode == 0, (proc.returncode, proc.stdout, proc.stderr)
    assert proc.stdout.strip() == "interrupted after the import: True True", proc.stdout
