"""Progress of a run's phases with tqdm (`tqdm.auto`, so notebooks get a widget), one bar per
phase, with the phase's real total and an ETA; silent with `--quiet` or when stderr is not a
terminal. Phases report once per block of steps, never per step."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, enabled: bool | None = None, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self._bar = None
        self._label = ""
        self._started = 0.0

    def begin(self, label: str, total: float = 0.0, unit: str = "it") -> None:
        self.close()
        self._label = label
        self._started = time.perf_counter()
        if self.enabled:
            from tqdm.auto import tqdm

            self._bar = tqdm(total=total or None, desc=f"{label:<9}", unit=unit, file=self.stream, leave=True,
                             dynamic_ncols=True, mininterval=0.1)

    def update(self, done: float, total: float, **postfix) -> None:
        """`done` of `total` units of the phase; `postfix` names a few numbers to show beside."""
        bar = self._bar
        if bar is None:
            return
        if total and bar.total != total:
            bar.total = total
        bar.n = done
        if postfix:
            bar.set_postfix(postfix, refresh=False)
        bar.refresh()

    def write(self, text: str, file=None) -> None:
        """A line on `file` (default stdout) that does not break the bar under way."""
        file = file or sys.stdout
        if self._bar is not None:
            self._bar.write(text, file=file)
        else:
            print(text, file=file, flush=True)

    def end(self, note: str = "") -> None:
        if self._bar is not None:
            if note:
                self._bar.set_postfix_str(note, refresh=False)
            self.close()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
