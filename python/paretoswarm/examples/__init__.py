"""Built-in examples shipped with the package (``paretoswarm demo`` uses them)."""

from importlib.resources import files
from pathlib import Path


def example_path(name: str) -> Path:
    """Path of a bundled example file, e.g. ``example_path("doughnut.yaml")``."""
    return Path(str(files(__name__).joinpath(name)))
