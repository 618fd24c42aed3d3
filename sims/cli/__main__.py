"""``python -m sims.cli``: the same command line as ``tractor-sim``."""

from __future__ import annotations

import sys

from sims.cli import main

if __name__ == "__main__":
    sys.exit(main())
