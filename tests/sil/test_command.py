"""The `airship-sil` process: a Ctrl-C that lands in a callback which cannot raise is not lost."""

from __future__ import annotations

import ctypes
import sys
import time

import pytest

from airship_sil.command import reraise_interrupts


def interrupt() -> None:
    raise KeyboardInterrupt


def wait_for_an_interrupt(most_s: float) -> None:
    """Python code to run until a KeyboardInterrupt comes (or `most_s` s pass)."""
    deadline = time.monotonic() + most_s
    while time.monotonic() < deadline:
        time.sleep(0.01)


def test_a_ctrl_c_inside_a_ctypes_callback_is_raised_again_in_the_main_thread(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """As numba's cache notifications are, while the cores load: ctypes cannot raise out of
    the callback and hands the KeyboardInterrupt to sys.unraisablehook, whose default prints a
    traceback and drops it."""
    monkeypatch.setattr(sys, 'unraisablehook', reraise_interrupts)
    callback = ctypes.CFUNCTYPE(None)(interrupt)
    callback()                             # ctypes reports it, the hook raises it again:
    with pytest.raises(KeyboardInterrupt):  # in the main thread's next Python code, which
        wait_for_an_interrupt(30.0)         # waits long: one after the block would stop pytest
    assert 'Traceback' not in capsys.readouterr().err


def test_other_unraisable_errors_keep_the_default_report(monkeypatch: pytest.MonkeyPatch,
                                                         capsys) -> None:
    monkeypatch.setattr(sys, 'unraisablehook', reraise_interrupts)

    def fail() -> None:
        raise ValueError('in a callback')

    ctypes.CFUNCTYPE(None)(fail)()
    time.sleep(0.05)
    assert 'ValueError: in a callback' in capsys.readouterr().err
