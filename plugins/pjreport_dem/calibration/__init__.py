"""DEM calibration lab (issue 7): reproduces Ji, Ni & Barla (2019) sections 2-3.

Modules: :mod:`.psd` (Eq. 1-3, Table 2), :mod:`.porosity` (Eq. 4-5, regular
packings), :mod:`.specimen` (radius expansion, Table 3), :mod:`.biaxial` (servo
consolidation, platen loading, Table 5 patterns, E50 / peak / residual, Mohr-Coulomb),
:mod:`.calibrate` (response-surface calibration against Table 4), :mod:`.config`
(the ``[calibration]`` project section), :mod:`.report` (HTML/PDF calibration report),
:mod:`.plugin` (``pjreport calibrate``) and :func:`run_calibration` (JSON contract).
See ``docs/calibration.md``.  Names are imported lazily (no numba on plugin load).
"""
__all__ = ["run_calibration", "CalibrationConfig"]


def __getattr__(name):
    if name == "run_calibration":
        from .calibrate import run_calibration

        return run_calibration
    if name == "CalibrationConfig":
        from .config import CalibrationConfig

        return CalibrationConfig
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
