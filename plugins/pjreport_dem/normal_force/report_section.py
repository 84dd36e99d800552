"""Report section of the DEM normal-force backend (placeholder, filled in below)."""
from pjreport import hookimpl
