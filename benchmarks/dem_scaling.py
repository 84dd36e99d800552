#!/usr/bin/env python3
"""Time per particle-step of the pjreport DEM engine from 5,000 to 200,000 discs.

The settled 20,000-disc benchmark bed is cut to a quarter (5k) or tiled (1, 4, 10:
20k, 80k, 200k discs); the seams are
healed for 2,000 damped steps, then the undamped bed (gravity on, LAMMPS-parity
contact law, same parameters as dem_vs_lammps.py) is timed.  Target: flat within 20 %.

    PYTHONPATH=src:plugins python benchmarks/dem_scaling.py --json scaling.json [--threads 2]
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import dem_vs_lammps  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(dem_vs_lammps.main(["--scaling", *sys.argv[1:]]))
