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
    assert shown == ["not wmm's"]  # wmm's records did not propagate while captured
    assert pickle.loads(pickle.dumps(records)) == records  # they travel as plain data
    log.warning("after")
    assert [r.getMessage() for r in caplog.records][-1] == "after"  # propagation restored


def test_replay_logs_each_message_once(caplog, monkeypatch):
    monkeypatch.setattr(relay, "_SHOWN", set())
    one = ("wmm.model.urdf_info", logging.WARNING, "link 'a' has an inertia ...")
    two = ("wmm.model.urdf_info", logging.WARNING, "link 'b' has an inertia ...")
    with caplog.at_level(logging.WARNING):
        assert relay.replay([one, two]) == 2
        assert relay.replay([two, one]) == 0  # a second worker's copies
        assert relay.replay(None) == 0
    assert [(r.name, r.levelno, r.getMessage()) for r in caplog.records] == [one, two]
