"""Progress on a terminal: model time simulated and spikes per second; silent otherwise."""

from __future__ import annotations

import sys
import time


class Progress:
    """One line per phase, redrawn in place at most ten times a second."""

    def __init__(self, enabled: bool | None = None, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self._label = ""
        self._started = 0.0
        self._last = 0.0

    def begin(self, label: str) -> None:
        self._label = label
        self._started = time.perf_counter()
        self._last = 0.0  # the first update always draws

    def update(self, done: float, total: float, model_ms: float | None = None, spikes: int | None = None) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1 and done < total:
            return
        self._last = now
        frac = 0.0 if total <= 0 else min(1.0, done / total)
        bar = "#" * int(frac * 24)
        text = f"\r{self._label:<10} [{bar:<24}] {100 * frac:5.1f}%"
        if model_ms is not None:
            text += f"  {model_ms / 1000:7.2f} s model"
        if spikes is not None and now > self._started:
            text += f"  {spikes / (now - self._started):9.0f} spikes/s"
        self.stream.write(text)
        self.stream.flush()

    def end(self, note: str = "") -> None:
        if not self.enabled:
            return
        took = time.perf_counter() - self._started
        self.stream.write(f"\r{self._label:<10} done in {took:6.1f} s {note}".ljust(79) + "\n")
        self.stream.flush()
