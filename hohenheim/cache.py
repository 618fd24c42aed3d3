"""Keep numba's on-disk cache honest across modules.

numba caches a compiled function keyed on its own source file only. The kernel inlines the
curves, and the MuJoCo coupling inlines the kernel, the terrain and the driver, so an edit in
one of those would leave a stale compiled caller behind. :func:`drop_stale_cache` removes a
module's cached machine code when any file it depends on has changed since it was cached.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path


def drop_stale_cache(module_file: str, dependencies: Iterable[str]) -> None:
    """Delete ``module_file``'s numba cache if its own or its dependencies' sources changed."""
    module = Path(module_file)
    folder = module.parent / "__pycache__"
    digest = hashlib.sha1()
    for name in (module_file, *dependencies):
        digest.update(Path(name).read_bytes())
    stamp = folder / f"{module.stem}.numba-deps"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for cached in list(folder.glob(f"{module.stem}.*.nbi")) + list(
            folder.glob(f"{module.stem}.*.nbc")
        ):
            cached.unlink(missing_ok=True)
        folder.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only install: numba then cannot cache there either
        return
