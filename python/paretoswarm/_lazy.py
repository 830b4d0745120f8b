"""Attributes of a package imported from its modules when first used (PEP 562), so that
``import paretoswarm`` or one reader does not import every module a command never needs."""

from __future__ import annotations

import importlib


def lazy_attributes(package: str, where: dict[str, str], namespace: dict):
    """The ``__getattr__`` and ``__dir__`` of ``package``: a name of ``where`` (name →
    module, relative to the package) is imported on first use and kept in ``namespace``
    (the package's globals)."""

    def __getattr__(name: str):
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
