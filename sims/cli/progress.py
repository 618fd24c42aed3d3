"""A small progress bar on stderr for long jobs (no dependency; silent for short ones)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Call with (done, total); draws a bar once the job has taken ``delay`` seconds of wall
    time, with the estimated time left. ``close()`` ends the line. Draws only on a terminal
    (logs and pipes stay clean)."""

    def __init__(
        self, label: str, unit: str = "s", delay: float = 1.0, stream: TextIO | None = None
    ):
        self.label = label
        self.unit = unit
        self.delay = delay
        self.stream = stream or sys.stderr
        self.start = time.perf_counter()
        self.drawn = False
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, done: float, total: float) -> None:
        elapsed = time.perf_counter() - self.start
        if not self.enabled or elapsed < self.delay or total <= 0:
            return
        fraction = min(max(done / total, 0.0), 1.0)
        left = elapsed * (1.0 - fraction) / fraction if fraction > 0 else float("nan")
        width = 30
        bar = "#" * int(round(width * fraction)) + "-" * (width - int(round(width * fraction)))
        self.stream.write(
            f"\r{self.label} [{bar}] {done:.4g}/{total:.4g} {self.unit}, {left:5.1f} s left"
        )
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        """Finish the bar's line (if one was drawn)."""
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False


#: What the first run says while numba compiles (once per process, on stderr).
COMPILING = "compiling the tyre kernel, first run only (numba caches the machine code)"
_announcing = False


def announce_compilation(stream: TextIO | None = None) -> None:
    """Say :data:`COMPILING` once (on ``stream``, default stderr) when numba starts compiling.
    numba fires its compile event only on a cold cache (no cached machine code fits), so a
    warm run says nothing."""
    global _announcing
    if _announcing:
        return
    from numba.core import event

    class Notice(event.Listener):
        said = False

        def on_start(self, evt: event.Event) -> None:
            if not self.said:
                self.said = True
                out = stream or sys.stderr
                out.write(f"tractor-sim: {COMPILING}\n")
                out.flush()

        def on_end(self, evt: event.Event) -> None:
            pass

    event.register("numba:compile", Notice())
    _announcing = True
