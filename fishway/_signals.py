"""Stopping a long run at a safe point: Ctrl-C (SIGINT) and SIGTERM finish the work in hand.

Inside ``with StopRequest() as stop:`` the first SIGINT or SIGTERM only sets ``stop.signal``; the
loop that polls it finishes its step, checkpoints and returns.  A second signal raises
KeyboardInterrupt at once (the last checkpoint stays as it was).  Outside the main thread, where
Python cannot take signals, it does nothing.
"""

from __future__ import annotations

import signal
import threading

EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}
"""The shell's exit status of a program ended by each signal (128 + its number)."""


class StopRequest:
    def __init__(self, on_first=None):
        """``on_first(signum)``: called once, in the handler, when the first signal comes (e.g. to
        pass it on to a child process)."""
        self.signal: int | None = None
        self.on_first = on_first
        self._old: dict[int, object] = {}

    def _handle(self, signum, frame) -> None:
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = signum
        if self.on_first is not None:
            self.on_first(signum)

    @property
    def name(self) -> str:
        return signal.Signals(self.signal).name if self.signal is not None else ""

    @property
    def exit_code(self) -> int:
        return EXIT_CODES.get(self.signal, 1)

    def __enter__(self) -> "StopRequest":
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)
        self._old.clear()
