"""How the ``wmm`` program ends (``wmm.__main__._exit``) and the run command's imports
(``wmm.cli._imports``): what ``sys.exit`` would do, without the interpreter's teardown."""

from __future__ import annotations

import gc
import subprocess
import sys
import textwrap


def _program(body: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(body)],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_exit_runs_the_atexit_handlers_flushes_and_keeps_the_code():
    proc = _program(
        """
        import atexit, sys
        from wmm.__main__ import _exit
        atexit.register(lambda: print("handler ran"))
        sys.stdout.write("buffered, no newline")
        _exit(3)
        """
    )
    assert proc.returncode == 3, proc
    assert proc.stdout == "buffered, no newlinehandler ran\n", proc


def test_exit_waits_for_a_running_thread_as_the_interpreter_does():
    # The thread prints a second after it starts, long after the main thread has called
    # _exit: only an exit that joins it (the interpreter's own, which _exit leaves the end
    # to while such a thread runs) shows its line. (A main thread slower than that to reach
    # _exit would let the line through whatever _exit does: the test cannot fail by load.)
    proc = _program(
        """
        import threading, time
        from wmm.__main__ import _exit
        def work():
            time.sleep(1.0)
            print("thread finished", flush=True)
        threading.Thread(target=work).start()
        _exit(4)
        """
    )
    assert proc.returncode == 4, proc
    assert proc.stdout == "thread finished\n", proc


def test_a_failed_flush_exits_with_120_as_cpython_does():
    proc = _program(
        """
        import sys
        from wmm.__main__ import _exit
        class Broken:
            def write(self, s): return len(s)
            def flush(self): raise BrokenPipeError(32, "Broken pipe")
        sys.stdout = Broken()
        _exit(0)
        """
    )
    assert proc.returncode == 120, proc


def test_run_imports_pause_the_collector_and_freeze_what_they_made_in_the_program(monkeypatch):
    import wmm.cli as cli

    before = gc.get_freeze_count()
    assert gc.isenabled()
    with cli._imports():  # main() called from Python: paused, nothing frozen
        assert not gc.isenabled()
        made = [[] for _ in range(100)]  # objects the collector tracks
    assert gc.isenabled()
    assert gc.get_freeze_count() == before
    monkeypatch.setattr(cli, "PROGRAM", True)  # the wmm program
    with cli._imports():
        more = [[] for _ in range(100)]
    assert gc.get_freeze_count() >= before + len(made) + len(more)
    gc.unfreeze()  # the suite's own objects back into the collections
    gc.disable()
    with cli._imports():
        pass
    assert not gc.isenabled()  # a collector the caller had paused stays paused
    gc.enable()
    gc.unfreeze()


def test_the_program_marks_itself_and_main_from_python_does_not():
    proc = _program(
        """
        import atexit, sys
        import wmm.cli as cli
        assert cli.main(["--version"]) == 0 and cli.PROGRAM is False
        atexit.register(lambda: print("program:", cli.PROGRAM))
        sys.argv = ["wmm", "--version"]
        from wmm.__main__ import run
        run()
        """
    )
    assert proc.returncode == 0, proc
    assert proc.stdout.endswith("program: True\n"), proc
