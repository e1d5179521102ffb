"""Imports of the optional heavy dependencies, with an error naming the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import MissingDependency


def import_optional(module: str, package: str, extra: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingDependency` naming ``pip install 'mpcwalk[extra]'``.

    Args:
        module: Module name (``pinocchio``).
        package: Distribution that provides it (``pin``).
        extra: mpcwalk extra that installs it (``wholebody``).
    """
    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise MissingDependency(package, extra) from error


def pinocchio() -> ModuleType:
    """The ``pinocchio`` module (extra ``wholebody``)."""
    return import_optional("pinocchio", "pin", "wholebody")


def placo() -> ModuleType:
    """The ``placo`` module (extra ``wholebody``)."""
    return import_optional("placo", "placo", "wholebody")
