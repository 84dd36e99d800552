"""pjreport: engineering report generator for pipe-jacking design.

Plugin authors write ``from pjreport import hookimpl``.
"""
from __future__ import annotations

__version__ = "0.1.0"

from pjreport.hookspecs import hookimpl  # noqa: E402  (re-exported for plugin authors)

__all__ = ["__version__", "hookimpl"]
