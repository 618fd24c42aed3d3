"""``python -m sims``: the same command line as ``tractor-sim``."""

from __future__ import annotations

from sims.cli import run

if __name__ == "__main__":
    run()
