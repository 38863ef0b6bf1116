"""Screenshots of a viewer page with headless Chromium (Debian's ``chromium``).

:func:`screenshot` runs::

    chromium --headless --no-sandbox --enable-unsafe-swiftshader --disable-gpu
        --virtual-time-budget=5000 --screenshot=FILE --window-size=1280,800
        --disable-background-networking --disable-component-update
        --disable-sync --no-first-run --disable-quic
        --user-data-dir=<a new empty folder> file:///.../page.html

WebGL runs on SwiftShader (software), so no GPU is needed; the options after
``--window-size`` keep Chromium from reaching for the network (a machine
without one would otherwise wait on it), and a fresh profile folder keeps runs
independent. ``--virtual-time-budget`` lets the page run 5 s of (virtual) time
before the picture is taken: meshcat's commands are ``data:`` fetches that
resolve after the page has loaded. An animation that plays on load has
moved on by then: take pictures of pages written with ``play=False``.

:func:`compose_inset` pastes a second screenshot into a corner of a first
(docs/img/meshcat.png: the whole scene, and the robot close up).
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import ViewerError

__all__ = ["CHROMIUM_NAMES", "chromium_command", "compose_inset", "find_chromium", "screenshot"]

#: Executable names tried, in order, by :func:`find_chromium`.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium() -> str | None:
    """Path of a Chromium executable on ``PATH`` (``$WMM_CHROMIUM`` first), or ``None``."""
    override = os.environ.get("WMM_CHROMIUM")
    if override:
        return shutil.which(override)
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def chromium_command(
    chromium: str,
    url: str,
    png: str | os.PathLike,
    profile: str | os.PathLike,
    size: tuple[int, int] = (1280, 800),
    budget_ms: int = 5000,
) -> list[str]:
    """The headless Chromium command line that renders ``url`` into ``png`` (module docstring)."""
    return [
        chromium,
        "--headless",
        "--no-sandbox",
        "--enable-unsafe-swiftshader",
        "--disable-gpu",
        f"--virtual-time-budget={int(budget_ms)}",
        f"--screenshot={png}",
        f"--window-size={int(size[0])},{int(size[1])}",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--disable-quic",
        f"--user-data-dir={profile}",
        url,
    ]


def screenshot(
    page: str | os.PathLike,
    png: str | os.PathLike,
    *,
    size: tuple[int, int] = (1280, 800),
    budget_ms: int = 5000,
    timeout: float = 90.0,
    chromium: str | None = None,
) -> Path:
    """Render ``page`` (an HTML file, or an ``http://127.0.0.1`` URL) into ``png``.

    The picture is written to a temporary name and renamed, so ``png`` is never
    half-written.

    Args:
        page: the HTML file, or a URL.
        png: where to write the PNG.
        size: window ``(width, height)`` [px].
        budget_ms: virtual time the page runs before the picture [ms].
        timeout: [s] before Chromium is stopped.
        chromium: the executable; default :func:`find_chromium`.

    Raises:
        ViewerError: no Chromium, it failed or timed out, or it wrote no picture.
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise ViewerError(
            "no Chromium found (tried $WMM_CHROMIUM and " + ", ".join(CHROMIUM_NAMES) + "); "
            "on Debian: apt-get install -y chromium"
        )
    text = str(page)
    if "://" in text:
        url = text
    else:
        p = Path(page).resolve()
        if not p.is_file():
            raise ViewerError(f"cannot take a screenshot of {page}: no such file")
        url = p.as_uri()
    out = Path(png)
    if not out.parent.is_dir():
        raise ViewerError(f"cannot write {out}: the folder {out.parent} does not exist")
    with tempfile.TemporaryDirectory(prefix="wmm-chromium-") as profile:
        tmp_png = out.parent / f".{out.name}.{os.getpid()}.tmp.png"
        cmd = chromium_command(exe, url, tmp_png, profile, size, budget_ms)
        try:
            proc = subprocess.run(
                cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout
            )
        except subprocess.TimeoutExpired as exc:
            tmp_png.unlink(missing_ok=True)
            raise ViewerError(f"{exe} took longer than {timeout:g} s to render {url}") from exc
        except OSError as exc:
            raise ViewerError(f"cannot run {exe}: {exc}") from exc
        if proc.returncode != 0 or not tmp_png.is_file() or tmp_png.stat().st_size == 0:
            tmp_png.unlink(missing_ok=True)
            tail = "\n".join((proc.stderr or "").strip().splitlines()[-6:])
            raise ViewerError(
                f"{exe} did not render {url} (exit code {proc.returncode}); its output ends with:\n{tail}"
            )
        os.replace(tmp_png, out)
    return out


def compose_inset(
    main: str | os.PathLike,
    inset: str | os.PathLike,
    out: str | os.PathLike,
    *,
    scale: float = 0.34,
    corner: str = "bottom-right",
    border: int = 3,
    margin: int = 12,
) -> Path:
    """Paste ``inset``, scaled by ``scale``, into a corner of ``main``; write ``out`` (PNG).

    Raises:
        ViewerError: an image cannot be read, or ``corner`` is not one of the four.
    """
    from PIL import Image, ImageOps  # Pillow: a meshcat dependency

    from ..atomic import atomic_write_bytes

    corners = ("top-left", "top-right", "bottom-left", "bottom-right")
    if corner not in corners:
        raise ViewerError(f"unknown corner {corner!r}; corners are {', '.join(corners)}")
    try:
        base = Image.open(main).convert("RGB")
        small = Image.open(inset).convert("RGB")
    except OSError as exc:
        raise ViewerError(f"cannot read a screenshot: {exc}") from exc
    w = max(1, round(base.width * scale))
    h = max(1, round(small.height * w / small.width))
    small = ImageOps.expand(
        small.resize((w, h), Image.Resampling.LANCZOS), border=border, fill=(60, 60, 60)
    )
    x = margin if corner.endswith("left") else base.width - small.width - margin
    y = margin if corner.startswith("top") else base.height - small.height - margin
    base.paste(small, (x, y))
    buf = io.BytesIO()
    base.save(buf, format="PNG", optimize=True)
    return atomic_write_bytes(out, buf.getvalue())
