"""A meshcat window without a server: records the scene and gives its static HTML.

``meshcat.Visualizer(window=OfflineWindow())`` takes every command a live
viewer takes. Each command is encoded exactly as meshcat's ``ViewerWindow``
sends it over ZeroMQ, and handed to meshcat's own server code
(``ZMQWebSocketBridge.handle_zmq``, which keeps the scene tree), so that
:meth:`OfflineWindow.static_html` is byte for byte what
``Visualizer.static_html()`` returns from a live server holding the same scene
(a test checks this) -- without a subprocess, ports or a browser.

meshcat 0.3.2's page inlines its viewer (``main.min.js``, three.js included) and
every command as a ``data:`` URI, so it renders offline: :func:`network_urls`
finds the URLs in a page, and the only ones meshcat's page has are XML
namespace names (``http://www.w3.org/1999/xhtml``), which are never fetched,
and the template ``ws://${location.host}`` of ``Viewer.connect()``, which the
static page never calls (it has no server to connect to).
"""

from __future__ import annotations

import re

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree
from meshcat.servers.zmqserver import ZMQWebSocketBridge

from ..errors import ViewerError

__all__ = ["XML_NAMESPACES", "OfflineWindow", "network_urls", "offline_visualizer"]

#: URLs that name XML namespaces; a browser never fetches them.
XML_NAMESPACES = frozenset(
    {
        "http://www.w3.org/1999/xhtml",
        "http://www.w3.org/2000/svg",
        "http://www.w3.org/1999/xlink",
        "http://www.w3.org/XML/1998/namespace",
        "http://www.w3.org/2000/xmlns/",
    }
)
_URL = re.compile(r"""\b(?:https?|wss?|ftp)://[^\s"'`<>()\\]+""", re.IGNORECASE)


def network_urls(html: str) -> list[str]:
    """The distinct network URLs in ``html``.

    XML namespace names (:data:`XML_NAMESPACES`) and JavaScript template
    literals (``ws://${location.host}``: not an address until a script fills
    it in) are left out.
    """
    found = {m.group(0).rstrip(".,;") for m in _URL.finditer(html)}
    return sorted(u for u in found if u not in XML_NAMESPACES and "${" not in u)


class _Bridge:
    """The attributes of ``ZMQWebSocketBridge`` that its ``handle_zmq`` uses."""

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.websocket_pool: set = set()
        self.zmq_socket = self  # handle_zmq replies through zmq_socket.send
        self.reply = b""

    def send(self, data: bytes) -> None:
        self.reply = data

    def forward_to_websockets(self, frames) -> None:  # no browser is connected
        pass

    def handle(self, frames: list[bytes]) -> bytes:
        ZMQWebSocketBridge.handle_zmq(self, frames)
        return self.reply


class OfflineWindow:
    """A stand-in for meshcat's ``ViewerWindow`` that keeps the scene in this process.

    Attributes:
        web_url: always ``None`` (no server).
        commands: how many commands were recorded.
    """

    web_url = None

    def __init__(self) -> None:
        self._bridge = _Bridge()
        self.commands = 0

    def send(self, command) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...)."""
        data = command.lower()
        frames = [data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        reply = self._bridge.handle(frames)
        if reply != b"ok":
            raise ViewerError(f"meshcat rejected a {data['type']!r} command: {reply.decode()!r}")
        self.commands += 1

    def get_scene(self) -> str:
        """The self-contained HTML page of the recorded scene (meshcat's own template)."""
        return self._bridge.handle([b"get_scene"]).decode("utf-8")

    @property
    def tree(self):
        """meshcat's scene tree (``TreeNode``): per path, the last object, transform, properties."""
        return self._bridge.tree

    def open(self):  # Visualizer.open() calls this
        raise ViewerError("an offline meshcat window has no server to open; write its HTML instead")

    def wait(self):
        raise ViewerError("an offline meshcat window has no server for a browser to connect to")

    def close(self) -> None:
        """Nothing to release."""


def offline_visualizer(window=None) -> meshcat.Visualizer:
    """A ``meshcat.Visualizer`` on ``window`` (default a new :class:`OfflineWindow`).

    Its window is ``vis.window``; ``vis.static_html()`` gives the page.
    """
    return meshcat.Visualizer(window=OfflineWindow() if window is None else window)
