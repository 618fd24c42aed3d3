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
