"""tractor-sim: MuJoCo tractor dynamics on the Hohenheim Tyre Model."""

#: The project's version (the one source: pyproject.toml reads it from here).
__version__ = "0.1.0"
