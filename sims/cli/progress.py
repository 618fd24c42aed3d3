"""Progress of long jobs on stderr (no dependency).

On a terminal: a bar redrawn in place, with the time left once there is a rate to estimate it
from. Elsewhere (a CI log, ``nohup``, a pipe): a plain line now and then, at most one per
:data:`LOG_INTERVAL_S` of wall time, so logs show that a long job lives while short jobs and
tests stay quiet.
"""

from __future__ import annotations

import atexit
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import TextIO

#: Least wall time (s) between two plain progress lines when stderr is not a terminal.
LOG_INTERVAL_S = 20.0


def _duration(seconds: float) -> str:
    """``"42 s"``, ``"3 min 05 s"``, ``"2 h 07 min"``."""
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{int(seconds // 60)} min {int(seconds % 60):02d} s"
    return f"{int(seconds // 3600)} h {int(seconds % 3600 // 60):02d} min"


class Progress:
    """Call with (done, total). On a terminal, draws a bar once the job has taken ``delay``
    seconds of wall time; elsewhere writes a plain line every ``interval`` seconds (none for a
    job shorter than that). ``note(message)`` prints a message on stdout without breaking the
    bar; ``close()`` ends the bar's line."""

    def __init__(
        self,
        label: str,
        unit: str = "s",
        delay: float = 1.0,
        stream: TextIO | None = None,
        interval: float = LOG_INTERVAL_S,
    ):
        self.label = label
        self.unit = unit
        self.delay = delay
        self.interval = interval
        self.stream = stream or sys.stderr
        self.start = time.perf_counter()
        self.drawn = False
        self.last_line = self.start  # wall time of the last plain line
        self.terminal = bool(getattr(self.stream, "isatty", lambda: False)())

    def _left(self, elapsed: float, fraction: float) -> str:
        if fraction <= 0.0 or elapsed <= 0.0:
            return "estimating time left"
        return f"{_duration(elapsed * (1.0 - fraction) / fraction)} left"

    def __call__(self, done: float, total: float) -> None:
        now = time.perf_counter()
        elapsed = now - self.start
        if total <= 0:
            return
        fraction = min(max(done / total, 0.0), 1.0)
        counts = f"{done:.4g}/{total:.4g} {self.unit}"
        if self.terminal:
            if elapsed < self.delay:
                return
            width = 30
            filled = int(round(width * fraction))
            bar = "#" * filled + "-" * (width - filled)
            self.stream.write(
                f"\r{self.label} [{bar}] {counts}, {self._left(elapsed, fraction)}\x1b[K"
            )
            self.drawn = True
        else:
            if now - self.last_line < self.interval or fraction >= 1.0:
                return
            self.last_line = now
            self.stream.write(
                f"{self.label}: {counts} ({fraction:.0%}) after {_duration(elapsed)}, "
                f"{self._left(elapsed, fraction)}\n"
            )
        self.stream.flush()

    def note(self, message: str) -> None:
        """Print ``message`` on stdout (ending the bar's line first)."""
        self.close()
        print(message, flush=True)

    def close(self) -> None:
        """Finish the bar's line (if one was drawn)."""
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False


#: What the first run says while numba compiles (once per command, on stderr).
COMPILING = "compiling the tyre kernel, first run only (numba caches the machine code)"
_announcing = False


def _first_to_say(token: Path) -> bool:
    """True for the first process (of a command and its forked workers) to claim ``token``."""
    try:
        os.close(os.open(token, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    except OSError:  # no temporary folder to coordinate in: say it anyway
        return True
    return True


def announce_compilation(stream: TextIO | None = None) -> None:
    """Say :data:`COMPILING` once (on ``stream``, default stderr) when numba starts compiling.

    numba fires its compile event only on a cold cache (no cached machine code fits), so a
    warm run says nothing. Worker processes forked by a sweep inherit the listener; a token
    file claimed by the first of them keeps the notice to one line per command."""
    global _announcing
    if _announcing:
        return
    from numba.core import event

    token = Path(tempfile.gettempdir()) / f"tractor-sim-compiling-{os.getpid()}"
    atexit.register(lambda: token.unlink(missing_ok=True))

    class Notice(event.Listener):
        said = False

        def on_start(self, evt: event.Event) -> None:
            if not self.said:
                self.said = True
                if _first_to_say(token):
                    out = stream or sys.stderr
                    out.write(f"tractor-sim: {COMPILING}\n")
                    out.flush()

        def on_end(self, evt: event.Event) -> None:
            pass

    event.register("numba:compile", Notice())
    _announcing = True
