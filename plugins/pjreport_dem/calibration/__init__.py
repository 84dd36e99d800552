"""DEM calibration lab (issue 7): reproduces Ji, Ni & Barla (2019) sections 2-3.

Modules: :mod:`.psd` (Eq. 1-3, Table 2), :mod:`.porosity` (Eq. 4-5, regular
packings), :mod:`.specimen` (radius expansion, Table 3), :mod:`.biaxial` (servo
consolidation, platen loading, Table 5 patterns, E50 / peak / residual, Mohr-Coulomb),
:mod:`.calibrate` (response-surface calibration against Table 4), :mod:`.config`
(the ``[calibration]`` project section) and :func:`run_calibration` (JSON contract).
See ``docs/calibration.md``.
"""
from .calibrate import run_calibration
from .config import CalibrationConfig

__all__ = ["run_calibration", "CalibrationConfig"]
