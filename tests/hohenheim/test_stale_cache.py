"""numba's cache of a module is dropped when a file it depends on changes, wherever numba keeps
it: beside the module and under ``NUMBA_CACHE_DIR`` (a cache there once outlived a change of
the kernel's output layout, and the stale compiled rig wrote past its arrays)."""

from __future__ import annotations

from pathlib import Path

import pytest
from numba.core import config

from hohenheim.cache import cache_folders, drop_stale_cache


def _cached(folder: Path, stem: str) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    files = [folder / f"{stem}.f-10.py311.nbi", folder / f"{stem}.f-10.py311.1.nbc"]
    for f in files:
        f.write_bytes(b"machine code")
    return files


@pytest.mark.parametrize("user_dir", [False, True])
def test_a_changed_dependency_drops_the_cache_wherever_numba_keeps_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, user_dir: bool
) -> None:
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "numba-cache") if user_dir else "")
    source = tmp_path / "pkg" / "caller.py"
    dependency = tmp_path / "pkg" / "callee.py"
    source.parent.mkdir()
    source.write_text("x = 1\n")
    dependency.write_text("y = 1\n")
    folders = cache_folders(str(source))
    assert folders[0] == source.parent / "__pycache__"
    assert (str(tmp_path / "numba-cache") in str(folders[1])) == user_dir
    drop_stale_cache(str(source), [str(dependency)])  # the first run stamps them
    kept = [f for folder in folders[: 1 + user_dir] for f in _cached(folder, "caller")]
    other = _cached(folders[0], "other")  # another module's cache beside it
    drop_stale_cache(str(source), [str(dependency)])  # nothing changed: kept
    assert all(f.exists() for f in kept + other)
    dependency.write_text("y = 2\n")
    drop_stale_cache(str(source), [str(dependency)])
    assert not any(f.exists() for f in kept)
    assert all(f.exists() for f in other)
