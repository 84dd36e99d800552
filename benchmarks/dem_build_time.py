"""Cold and warm `pjreport build` of the DEM project (issue 8 speed targets: cold < 5 min, warm < 10 s).

Cold: an empty cache directory (PJREPORT_CACHE_DIR), so every DEM section runs; warm: the
same build again, all sections from the cache. All three outputs (json, html, pdf). The
1-minute load average before and after each run is recorded (the host is shared).

    python benchmarks/dem_build_time.py [--project projects/wuai-slurry-dem.toml] [--json benchmarks/results/dem_build_time.json]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def build(project: Path, out: Path, cache: Path) -> dict:
    env = {**os.environ, "PJREPORT_CACHE_DIR": str(cache)}
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    cpu0 = os.times()
    subprocess.run([sys.executable, "-m", "pjreport.cli", "build", str(project), "-o", str(out), "-q"],
                   check=True, capture_output=True, env=env, cwd=ROOT)
    cpu1 = os.times()
    return {"wall_s": time.perf_counter() - t0,
            "cpu_s": (cpu1.children_user - cpu0.children_user) + (cpu1.children_system - cpu0.children_system),
            "load_before": load0, "load_after": os.getloadavg()[0]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--project", default=str(ROOT / "projects" / "wuai-slurry-dem.toml"))
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "dem_build_time.json"))
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache, out = Path(tmp) / "cache", Path(tmp) / "out"
        cold = build(Path(a.project), out, cache)
        print("cold", json.dumps(cold), flush=True)
        warm = build(Path(a.project), out, cache)
        print("warm", json.dumps(warm), flush=True)
        results = json.loads((out / "results.json").read_text())
    res = {"project": Path(a.project).name, "cold": cold, "warm": warm,
           "targets": {"cold_s": 300, "warm_s": 10}, "cold_met": cold["wall_s"] < 300, "warm_met": warm["wall_s"] < 10,
           "normal_force_kN_per_m": {k: v[0] for k, v in results["normal_force"]["by_envelope"].items()},
           "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    Path(a.json).write_text(json.dumps(res, indent=1))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
