"""The progress of a sweep: a tqdm bar of runs done and failed, and a closing summary.

The bar is :mod:`tqdm.auto` (a widget in a notebook, a redrawn line on a terminal); a run
on dask.distributed may show dask's own bar instead (see
:func:`shaftpad.analysis.studies.sweep.executors.run_dask`).
"""

from __future__ import annotations

import sys
import time as _time
from typing import TextIO

from tqdm.auto import tqdm

__all__ = ["Progress"]


class _Bar(tqdm):
    """tqdm without its monitor thread (which only redraws a bar idle for 10 s), so that a
    pool's workers can be forked from a process with no other thread."""

    monitor_interval = 0

#: seconds between two redraws of the bar on a terminal (elsewhere: every tenth of a minute)
PROGRESS_REFRESH = 0.2
NOT_A_TERMINAL_REFRESH = 6.0


class Progress:
    """Runs done out of ``total`` (``done`` of them, ``failed`` failed, taken from the output
    file) on ``stream``; None for silence."""

    def __init__(self, total: int, done: int, failed: int, stream: TextIO | None,
                 bar: bool = True) -> None:
        self.total, self.done, self.failed, self.stream = total, done, failed, stream
        self.start_done, self.start = done, _time.perf_counter()
        tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self.bar = _Bar(total=total, initial=done, file=stream, unit="run", desc="sweep",
                        disable=stream is None or not bar, dynamic_ncols=True,
                        mininterval=PROGRESS_REFRESH if tty else NOT_A_TERMINAL_REFRESH,
                        postfix={"failed": failed})

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        if failed:
            self.bar.set_postfix(failed=self.failed, refresh=False)
        self.bar.update(1)

    def note(self, text: str) -> None:
        """One line that does not break the bar (a checkpoint that failed); on stderr when
        the bar is silent, since a result not saved must never go unnoticed."""
        self.bar.write(text, file=self.stream if self.stream is not None else sys.stderr)

    def close(self) -> None:
        """End the bar with a summary: runs computed now, reused from the file, time."""
        self.bar.close()
        if self.stream is None:
            return
        ran = self.done - self.start_done
        elapsed = _time.perf_counter() - self.start
        self.stream.write(f"sweep: {ran} runs computed in {elapsed:.1f} s, "
                          f"{self.start_done} taken from the output file, "
                          f"{self.done}/{self.total} done, {self.failed} failed\n")
        self.stream.flush()
