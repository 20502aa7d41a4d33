"""sensorimotor_common.cli: an interrupt that lands in a finalizer is not lost."""
import gc
import signal

import pytest

from sensorimotor_common import cli


@pytest.fixture(autouse=True)
def default_sigint():
    """Ctrl-C as a shell gives it to a command, whatever the test runner set (colcon's test
    runner or an rclpy context installs its own SIGINT handling, or ignores it)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


class _InterruptedWhileFreed:
    """An object whose finalizer is where Ctrl-C arrives (as in numba's compiler objects)."""

    def __del__(self):
        raise KeyboardInterrupt


def _looper(at_step: int, interrupt, steps: list):
    """An entry point whose row loop polls for interrupts, calling ``interrupt()`` at step
    ``at_step``; the steps it ran go into ``steps``."""
    @cli.entry_point('looper')
    def main():
        for step in range(1000):
            cli.raise_if_interrupted()
            steps.append(step)
            if step == at_step:
                interrupt()
        return 0
    return main


def test_an_interrupt_swallowed_by_a_finalizer_stops_the_loop_with_one_line(capsys):
    def freed():
        _InterruptedWhileFreed()                  # freed at once: its KeyboardInterrupt is lost
        gc.collect()
    steps = []
    assert _looper(3, freed, steps)() == cli.EXIT_INTERRUPTED
    assert steps == [0, 1, 2, 3]
    err = capsys.readouterr().err
    assert err == 'looper: interrupted\n'         # no "Exception ignored in ..." traceback


def test_other_unraisable_errors_are_still_reported_and_nothing_is_pending(monkeypatch):
    reported = []
    monkeypatch.setattr('sys.unraisablehook', lambda u: reported.append(u.exc_type))

    class _Broken:
        def __del__(self):
            raise ValueError('broken finalizer')

    @cli.entry_point('looper')
    def main():
        _Broken()
        gc.collect()
        cli.raise_if_interrupted()               # nothing pending: no interrupt
        return 0

    assert main() == 0
    assert reported == [ValueError]              # reported by the hook that was in place


def test_an_error_that_follows_ctrl_c_is_reported_as_the_interrupt(capsys):
    """numba interrupted mid-compile raises RuntimeError('no compiled object yet ...') later:
    the user pressed Ctrl-C, and that is what is said (one line, exit 130)."""
    import os
    import signal

    @cli.entry_point('compiler')
    def main():
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except KeyboardInterrupt:
            pass                                 # a library that catches it and breaks
        raise RuntimeError('no compiled object yet')

    assert main() == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err == 'compiler: interrupted\n'
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler   # restored

    @cli.entry_point('plain')
    def plain():
        raise RuntimeError('a real bug')

    with pytest.raises(RuntimeError, match='a real bug'):   # without Ctrl-C: not hidden
        plain()


def test_an_interrupt_a_library_caught_stops_the_loop_at_the_next_step(capsys):
    import os

    def caught():
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except KeyboardInterrupt:
            pass                                  # caught and dropped inside a library
    steps = []
    assert _looper(1, caught, steps)() == cli.EXIT_INTERRUPTED and steps == [0, 1]
    assert capsys.readouterr().err == 'looper: interrupted\n'
