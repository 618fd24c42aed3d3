"""MJCF models: ``tractor.xml`` (the vehicle) and ``scene.xml`` (ground, light, cameras)."""

from __future__ import annotations

import pathlib
from importlib.resources import files

__all__ = ["model_dir"]


def model_dir() -> pathlib.Path:
    """Directory holding the MJCF files of this package."""
    return pathlib.Path(str(files("models")))
