"""pjreport DEM backend plugin: a 2D soft-disc discrete element engine (numba).

The engine lives in :mod:`pjreport_dem.engine`; its public entry point is
:class:`pjreport_dem.engine.Simulation`.  See ``docs/dem.md``.
"""
from .engine import Simulation, MeasurementCircle, DEMBlowUpError

__all__ = ["Simulation", "MeasurementCircle", "DEMBlowUpError"]
