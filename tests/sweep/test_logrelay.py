"""wmm.logrelay: what a worker logs is collected instead of shown, and the caller shows each
message once."""

from __future__ import annotations

import logging
import pickle

import wmm.logrelay as relay


def test_captured_collects_warnings_and_shows_nothing(capsys, caplog):
    log = logging.getLogger("wmm.some.module")
    with caplog.at_level(logging.DEBUG), relay.captured() as records:
        log.info("not collected: below WARNING")
        log.warning("the %s inertia", "antenna")
        log.error("an error")
        logging.getLogger("other").warning("not wmm's")
    assert records == [
        ("wmm.some.module", logging.WARNING, "the antenna inertia"),
        ("wmm.some.module", logging.ERROR, "an error"),
    ]
    shown = [r.getMessage() for r in caplog.records]
    # wmm's WARNING and above were not shown while captured; the rest went on as before
    assert shown == ["not collected: below WARNING", "not wmm's"]
    assert pickle.loads(pickle.dumps(records)) == records  # they travel as plain data
    log.warning("after")
    assert [r.getMessage() for r in caplog.records][-1] == "after"  # shown again after


def test_replay_logs_each_message_once(caplog, monkeypatch):
    monkeypatch.setattr(relay, "_SHOWN", set())
    one = ("wmm.model.urdf_info", logging.WARNING, "link 'a' has an inertia ...")
    two = ("wmm.model.urdf_info", logging.WARNING, "link 'b' has an inertia ...")
    with caplog.at_level(logging.WARNING):
        assert relay.replay([one, two]) == 2
        assert relay.replay([two, one]) == 0  # a second worker's copies
        assert relay.replay(None) == 0
    assert [(r.name, r.levelno, r.getMessage()) for r in caplog.records] == [one, two]


def test_captures_in_threads_keep_their_own_records(caplog):
    """A Dask worker runs tasks in threads: each capture gets its own thread's records, a
    thread that does not capture is shown as before, and the logger is as it was after."""
    import threading

    log = logging.getLogger("wmm.threads")
    inside, release = threading.Barrier(3, timeout=60.0), threading.Event()  # no hang
    got: dict[str, list] = {}

    def task(name: str) -> None:
        with relay.captured() as records:
            inside.wait()  # both captures active at once
            log.warning("from %s", name)
            release.wait(60.0)
        got[name] = records

    threads = [threading.Thread(target=task, args=(n,)) for n in ("A", "B")]
    with caplog.at_level(logging.WARNING):
        for t in threads:
            t.start()
        inside.wait()
        log.warning("not captured")  # this thread captures nothing: shown
        release.set()
        for t in threads:
            t.join(60.0)
    assert got == {n: [("wmm.threads", logging.WARNING, f"from {n}")] for n in ("A", "B")}
    assert [r.getMessage() for r in caplog.records] == ["not captured"]
    wmm_logger = logging.getLogger("wmm")
    assert wmm_logger.propagate and not any(
        isinstance(h, relay._Relay) for h in wmm_logger.handlers
    )


def test_a_task_that_raises_logs_its_records_here(caplog):
    with caplog.at_level(logging.WARNING):
        try:
            with relay.captured():
                logging.getLogger("wmm.fails").warning("before the error")
                raise ValueError("the task failed")
        except ValueError:
            pass
    assert [r.getMessage() for r in caplog.records] == ["before the error"]
