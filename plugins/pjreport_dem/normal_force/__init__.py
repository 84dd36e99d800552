"""The ``dem`` normal-force backend (issue 8): plane-strain DEM sections along the drive.

Registered through the entry point ``normal_dem = "pjreport_dem.normal_force"``; the
model is in :mod:`.backend`, one section's physics in :mod:`.section`, state-array
helpers in :mod:`.engine_ops`, the report section in :mod:`.report_section`.
"""
from pjreport import hookimpl

from .backend import MODEL, DemNormalForce, Options

__all__ = ["MODEL", "DemNormalForce", "Options"]


@hookimpl
def pjreport_normal_force_models():
    return [MODEL]
