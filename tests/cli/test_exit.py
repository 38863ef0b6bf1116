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


def test_a_run_collects_no_more_after_the_simulation_in_the_program_only(tmp_path):
    """``wmm run`` writes its files and plots without cyclic collections in the program (it
    ends without one anyway); ``main()`` from Python leaves the collector as it found it."""
    from helpers import free_scenario_text

    scenario = tmp_path / "free.yaml"
    scenario.write_text(free_scenario_text(extra="simulation: {duration: 0.2}\n"))
    proc = _program(
        f"""
        import atexit, gc, sys
        import wmm.cli as cli
        run = ["run", {str(scenario)!r}, "--quiet", "--out"]
        cli.main([*run, {str(tmp_path / "a")!r}])
        print("from Python:", gc.isenabled())
        atexit.register(lambda: print("program:", gc.isenabled()))
        sys.argv = ["wmm", *run, {str(tmp_path / "b")!r}]
        from wmm.__main__ import run
        run()
        """
    )
    assert proc.returncode in (0, 1), proc  # the goal is not reached in 0.2 s: exit 1
    assert "from Python: True\n" in proc.stdout and proc.stdout.endswith("program: False\n"), proc
    assert (tmp_path / "b" / "summary.json").is_file()
