"""Digests of a results folder, for the behaviour-preservation test of the shipped scenarios.

``summary.json`` is digested as canonical JSON (sorted keys) without the values that
measure the machine rather than the run (wall times, the real-time factor, the
package version); ``trajectory.csv`` byte for byte. ``python tests/digests.py DIR...``
prints the digests of results folders (``tests/data/scenario_digests.json`` was made
so, from runs of the shipped scenarios on the commit it names).
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from pathlib import Path

__all__ = ["MACHINE_KEYS", "NEWER_KEYS", "canonical_summary", "fingerprint", "folder_digests"]

#: summary.json keys (at any depth) that depend on the machine, the install or the release,
#: not the run (``kernel``: which stage evaluation ran, in summaries of older versions).
MACHINE_KEYS = frozenset({"wall_time_s", "real_time_factor", "wmm_version", "kernel"})
#: summary.json keys added after the stored digests were made: the digests keep saying that
#: the run is the same (every older key and trajectory.csv), and these keys' values are
#: checked by their own tests (tests/scenario/test_joint_use.py).
NEWER_KEYS = frozenset({"joint_use"})


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in MACHINE_KEYS | NEWER_KEYS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def canonical_summary(summary: dict) -> str:
    """summary.json as sorted-key JSON without :data:`MACHINE_KEYS`."""
    return json.dumps(_strip(summary), sort_keys=True)


def folder_digests(folder: str | Path) -> dict[str, str]:
    """``{"summary": sha256, "trajectory": sha256}`` of a results folder."""
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    return {
        "summary": hashlib.sha256(canonical_summary(summary).encode()).hexdigest(),
        "trajectory": hashlib.sha256((folder / "trajectory.csv").read_bytes()).hexdigest(),
    }


def fingerprint() -> dict[str, str]:
    """What floating-point results can depend on besides the code: the CPU and the numeric
    libraries (bit-identical digests are only expected where these match)."""
    from importlib import metadata

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for dist in ("numpy", "scipy", "pin", "python-fcl", "pymoo"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = "absent"
    return {"cpu": cpu, "python": platform.python_version(), **versions}


if __name__ == "__main__":  # pragma: no cover - a maintenance tool
    out = {Path(d).name: folder_digests(d) for d in sys.argv[1:]}
    print(json.dumps({"fingerprint": fingerprint(), "digests": out}, indent=2))
