"""Parametric biaxial studies of the paper's Figs. 9-11 (issue 7), JSON out.

    PYTHONPATH=src:plugins python benchmarks/calibration_parametric.py projects/shenyang-sand-calibration.toml \
        --study patterns|confining|aspect [--workers 2] --json OUT.json

* patterns (Fig. 9): the four Table 5 loading patterns at 200 kPa;
* confining (Fig. 10): sigma_3 = 100, 200, 400, 800 kPa;
* aspect (Fig. 11): W = 0.3 m, H = 0.3 / 0.6 / 1.2 m at 200 kPa.
Loading microparameters from the file's [calibration.loading] (the paper's set by
default); each run goes to max_axial_strain.  Curves are downsampled to 200 points.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from multiprocessing import get_context
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT / "src", ROOT / "plugins"):
    sys.path.insert(0, str(p))

from calibration_run import load_config  # noqa: E402


def _job(cfg, height, sigma3, pattern, workdir):
    from pjreport_dem.calibration.biaxial import Microparameters
    from pjreport_dem.calibration.calibrate import biaxial_job, biaxial_spec, specimen_spec
    from pjreport_dem.calibration.specimen import generate_specimen

    sspec = replace(specimen_spec(cfg), height=height)
    path = Path(workdir) / f"spec_{height:g}_{sigma3:g}_{pattern}.npz"
    sp = generate_specimen(sspec)
    sp.sim.save(path)
    lo = cfg.loading
    bspec = replace(biaxial_spec(cfg, sigma3, Microparameters(lo.kn_N_per_m, lo.ks_N_per_m, lo.mu), True),
                    pattern=pattern)
    from pjreport_dem.calibration.biaxial import consolidate
    from pjreport_dem.engine import Simulation
    sim = Simulation.load(path)
    consolidate(sim, bspec, bspec.consolidation, sspec.circle)
    sim.save(path)
    out = biaxial_job(str(path), bspec, sspec.circle, sspec.density)
    out.update(height_m=height, pattern=pattern, particles=sp.sim.n_particles, specimen_porosity=sp.porosity)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("project")
    ap.add_argument("--study", choices=("patterns", "confining", "aspect"), required=True)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", required=True)
    a = ap.parse_args(argv)
    cfg = load_config(a.project, None)
    h = cfg.specimen.height_m
    cases = {"patterns": [(h, 200e3, p) for p in ("constant", "decreased", "increased", "varying")],
             "confining": [(h, s * 1e3, "constant") for s in (100, 200, 400, 800)],
             "aspect": [(H, 200e3, "constant") for H in (0.3, 0.6, 1.2)]}[a.study]
    t0 = time.perf_counter()
    wd = tempfile.mkdtemp(prefix="pjreport-param-")
    with ProcessPoolExecutor(a.workers, mp_context=get_context("spawn")) as pool:
        futs = [pool.submit(_job, cfg, *c, wd) for c in cases]
        res = []
        for f in futs:
            res.append(f.result())
            print(f"[{a.study}] {len(res)}/{len(cases)} done, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    Path(a.json).write_text(json.dumps({"study": a.study, "runs": res, "seconds": time.perf_counter() - t0,
                                        "load_average": list(os.getloadavg())}, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
