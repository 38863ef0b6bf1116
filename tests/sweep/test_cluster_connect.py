"""``--cluster``: the address checked before anything is read or connected, and the whole
connect (TCP, Dask's handshake, a first call to the scheduler) under one deadline: a peer
that is not a Dask scheduler is bad input (exit 2) within it, never an internal error or a
hang."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading

import pytest
from helpers import REPO, free_scenario_text
from hypothesis import given, settings
from hypothesis import strategies as st

import wmm.sweep.pool as pool
from wmm.cli import EXIT_BAD_INPUT, main
from wmm.errors import WmmError
from wmm.sweep.pool import Task, connect_cluster, parse_cluster_address, run_tasks

pytest.importorskip("distributed")


class Peer:
    """A throwaway TCP server on 127.0.0.1 that answers every connection with ``reply``
    (None: accepts and stays silent, reading what it is sent)."""

    def __init__(self, reply: bytes | None) -> None:
        self.reply = reply
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:  # closed
                return
            self.conns.append(conn)
            if self.reply is not None:
                try:
                    conn.sendall(self.reply)
                except OSError:
                    pass

    def close(self) -> None:
        self.sock.close()
        for c in self.conns:
            c.close()


REPLIES = {
    "random-bytes": os.urandom(4096),
    "http": b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
    "all-ones": b"\xff" * 64,
    "short-frame-header": b"\x01\x00\x00\x00",
}


@pytest.fixture
def peer(request):
    p = Peer(request.param)
    yield p
    p.close()


@pytest.mark.parametrize("peer", list(REPLIES.values()), ids=list(REPLIES), indirect=True)
def test_a_peer_that_is_not_a_scheduler_is_bad_input(peer):
    with pytest.raises(WmmError, match=f"--cluster {peer.address}: ") as info:
        connect_cluster(peer.address, timeout=3.0)
    assert "not a Dask scheduler" in str(info.value) or "no answer" in str(info.value)


@pytest.mark.parametrize("peer", [None], ids=["silent"], indirect=True)
def test_a_peer_that_accepts_and_never_answers_is_refused_at_the_deadline(peer, monkeypatch):
    """It once hung for ever: Dask's connect timeout ends at the TCP connection."""
    monkeypatch.setattr(pool, "CONNECT_TIMEOUT", 2.0)
    with pytest.raises(WmmError, match="no answer from a Dask scheduler within 2 s"):
        run_tasks("sweep_tasks:square", [Task("a", {"x": 1})], print, cluster=peer.address)


@pytest.mark.parametrize("peer", [None, REPLIES["http"]], ids=["silent", "http"], indirect=True)
def test_wmm_sweep_exits_2_with_one_line(peer, tmp_path):
    """Through the command line, in a process of its own (no signal, no exit 4, no
    traceback), the deadline set short through the module's constant."""
    (tmp_path / "free.yaml").write_text(free_scenario_text())
    spec = tmp_path / "sweep.yaml"
    spec.write_text("scenarios: [free.yaml]\n")
    code = (
        "import sys; import wmm.sweep.pool as p; p.CONNECT_TIMEOUT = 2.0; "
        "from wmm.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    args = ["sweep", spec, "--cluster", peer.address, "--out", tmp_path / "out", "--quiet"]
    proc = subprocess.run(
        [sys.executable, "-c", code, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
    )
    assert proc.returncode == EXIT_BAD_INPUT, proc
    assert proc.stderr.count("\n") == 1 and f"--cluster {peer.address}: " in proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr


@pytest.mark.parametrize(
    "address, words",
    [
        ("http://x", "the scheme 'http':// is not taken"),
        ("tcp://" + "a" * 10_000 + ":8786", "(10011 characters)"),
        ("tcp://" + "a" * 254 + ":8786", "is not a host name"),
        ("inproc://", "the scheme 'inproc':// is not taken"),
        ("tls://scheduler:8786", "the scheme 'tls':// is not taken"),
        ("", "not tcp://HOST:PORT"),
        ("tcp://scheduler:port", "not tcp://HOST:PORT"),
        ("tcp://scheduler:0", "port 0 is not in 1-65535"),
        ("tcp://scheduler:65536", "port 65536 is not in 1-65535"),
        ("tcp://scheduler", "not tcp://HOST:PORT"),
        ("tcp://[12345::]:8786", "is not an IPv6 address"),
        ("tcp://sched uler:8786", "is not a host name"),
        ("scheduler:8786", "not tcp://HOST:PORT"),
    ],
)
def test_a_bad_address_is_refused_before_the_sweep_file_is_read(tmp_path, capsys, address, words):
    spec = tmp_path / "missing.yaml"  # not even read
    argv = ["sweep", str(spec), "--cluster", address, "--out", str(tmp_path / "o"), "--quiet"]
    assert main(argv) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert words in err and "the accepted form is tcp://HOST:PORT" in err, err
    assert len(err) < 600 and not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "address", ["tcp://127.0.0.1:8786", "tcp://[::1]:1", "tcp://scheduler.lab-2.example:65535"]
)
def test_good_addresses_pass(address):
    assert parse_cluster_address(address) == address


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(
        st.text(max_size=40),
        st.builds(
            lambda h, p: f"tcp://{h}:{p}",
            st.text(st.characters(codec="ascii"), max_size=20),
            st.one_of(st.integers(-5, 70_000).map(str), st.text(max_size=6)),
        ),
    )
)
def test_any_text_is_an_address_or_refused_by_name(text):
    try:
        got = parse_cluster_address(text)
    except WmmError as exc:
        assert "the accepted form is tcp://HOST:PORT" in str(exc)
    else:
        assert got == text and text.startswith("tcp://")
        assert 1 <= int(text.rpartition(":")[2]) <= 65535
