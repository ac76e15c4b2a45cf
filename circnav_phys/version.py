"""The package's version, for summaries and ``circnav --version``-like reports.

Apart from ``circnav_phys/__init__.py`` so that modules can ask for it without importing
the package's public face (and the import cycle that would make).
"""

from __future__ import annotations

import functools

__all__ = ["version"]


@functools.cache
def version() -> str:
    """The installed distribution's version; ``0.0.0+source`` in an uninstalled tree.

    Read once per process (issue 23: reading the distribution's metadata cost 0.4-0.8 ms,
    paid by every sample of a sweep for its summary): a process reports the version it
    was started with, even if the package is reinstalled while it runs."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("circnav-phys")
    except PackageNotFoundError:  # running from a source tree without installing
        return "0.0.0+source"
