"""2D soft-disc DEM engine (numba).  Public API: :class:`Simulation`.

Modules: ``state`` (SoA arrays, save/load), ``contact`` (linear contact law),
``neighbors`` (cell grid + Verlet list + history transfer), ``integrate`` (step loop),
``walls``, ``clumps``, ``bonds``, ``measure`` (measurement circles), ``timestep``,
``errors``.
"""
import os as _os

import numba as _numba

# numba's OpenMP layer stalls at every parallel region on a busy machine (threads go
# to sleep and are woken late: 2 threads ran 5x slower than 1 on the shared bench
# host); its own workqueue pool does not.  An explicit NUMBA_THREADING_LAYER wins.
if "NUMBA_THREADING_LAYER" not in _os.environ:
    _numba.config.THREADING_LAYER = "workqueue"

from .errors import DEMBlowUpError, DEMInputError  # noqa: E402
from .measure import MeasurementCircle, lens_area  # noqa: E402
from .simulation import Simulation  # noqa: E402
from .timestep import contact_duration, restitution, zeta_for_restitution  # noqa: E402

__all__ = ["Simulation", "MeasurementCircle", "DEMBlowUpError", "DEMInputError",
           "lens_area", "contact_duration", "restitution", "zeta_for_restitution"]
