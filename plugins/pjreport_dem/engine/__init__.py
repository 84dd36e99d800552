"""2D soft-disc DEM engine (numba).  Public API: :class:`Simulation`.

Modules: ``state`` (SoA arrays, save/load), ``contact`` (linear contact law),
``neighbors`` (cell grid + Verlet list + history transfer), ``integrate`` (step loop),
``walls``, ``clumps``, ``bonds``, ``measure`` (measurement circles), ``timestep``,
``errors``.
"""
from .errors import DEMBlowUpError, DEMInputError
from .measure import MeasurementCircle, lens_area
from .simulation import Simulation
from .timestep import contact_duration, restitution, zeta_for_restitution

__all__ = ["Simulation", "MeasurementCircle", "DEMBlowUpError", "DEMInputError",
           "lens_area", "contact_duration", "restitution", "zeta_for_restitution"]
