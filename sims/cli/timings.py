"""Where a command's time goes (``--timings``): the wall and CPU time of each of its phases.

A phase's CPU time is split into this process's (``time.process_time``) and its worker
processes' (``RUSAGE_CHILDREN``: a sweep's local workers, counted once they have ended). The
first phase, the start-up, runs from the process's start (on Linux read from
``/proc/self/stat``; elsewhere unknown) to the command's first line; it holds the interpreter,
the imports and the parsing of the arguments. The last line adds up the CPU time of all
processes and divides it by the cores: no overlap of the phases could end the command sooner.
"""

from __future__ import annotations

import os
import time

from sims.machine import cores

try:
    import resource
except ImportError:  # not POSIX: the workers' CPU time is unknown
    resource = None  # type: ignore[assignment]


def _workers_cpu() -> float:
    """CPU time (s) of this process's ended child processes, 0 where unknown."""
    if resource is None:
        return 0.0
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def cpu_seconds() -> float:
    """CPU time (s) of this process and of its ended child processes (theirs included)."""
    return time.process_time() + _workers_cpu()


def seconds_since_start() -> float | None:
    """Wall time (s) since this process started, to the kernel's clock tick (Linux), or None
    where the system does not tell."""
    try:
        with open("/proc/self/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime") as uptime:
            up = float(uptime.read().split()[0])
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22, starttime
    except (OSError, ValueError, IndexError):
        return None
    return max(up - started, 0.0)


class Timings:
    """A command's phases, each ended by :meth:`mark`; :meth:`lines` reports them. Disabled, it
    records nothing and reports nothing."""

    def __init__(self, enabled: bool) -> None:
        """Start timing (the start-up phase ends here)."""
        self.enabled = enabled
        #: (phase, wall s or None, this process's CPU s, the workers' CPU s)
        self.rows: list[tuple[str, float | None, float, float]] = []
        self._wall = time.perf_counter()
        self._cpu = time.process_time()
        self._workers = _workers_cpu()
        if enabled:
            startup = "start-up (interpreter, imports, arguments)"
            self.rows.append((startup, seconds_since_start(), self._cpu, self._workers))

    def mark(self, phase: str) -> None:
        """End ``phase``: the time since the last mark (or the start) is its own."""
        if not self.enabled:
            return
        wall, cpu, workers = time.perf_counter(), time.process_time(), _workers_cpu()
        self.rows.append((phase, wall - self._wall, cpu - self._cpu, workers - self._workers))
        self._wall, self._cpu, self._workers = wall, cpu, workers

    def lines(self) -> list[str]:
        """The report: a line per phase (wall s, this process's CPU s, its workers' CPU s), the
        totals and the least wall time the CPU time allows on this machine's cores."""
        if not self.enabled:
            return []
        width = max(len(row[0]) for row in self.rows) + 2
        lines = ["  timings: wall s, CPU s of this process, CPU s of its workers"]
        for phase, wall, cpu, workers in self.rows:
            text = "-" if wall is None else f"{wall:.2f}"
            lines.append(f"    {phase:<{width}}{text:>7}{cpu:>7.2f}{workers:>7.2f}")
        known = [row[1] for row in self.rows if row[1] is not None]
        wall_text = f"{sum(known):.2f}" if len(known) == len(self.rows) else "-"
        process_cpu = sum(row[2] for row in self.rows)
        workers_cpu = sum(row[3] for row in self.rows)
        total_cpu = process_cpu + workers_cpu
        lines.append(f"    {'total':<{width}}{wall_text:>7}{process_cpu:>7.2f}{workers_cpu:>7.2f}")
        n = cores()
        lines.append(
            f"    all processes' CPU time, {total_cpu:.2f} s, on {n} core(s): at least "
            f"{total_cpu / n:.2f} s of wall time, however the phases overlapped"
        )
        return lines
