"""matplotlib with its Agg backend: every picture of the package renders without a display."""

from __future__ import annotations


def pyplot():
    """``matplotlib.pyplot``, on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt
