"""Wall time of a cold `pjreport build` (Python start-up included) against the 15 s budget.

Peer measured in the same run: a bare `python -c "import weasyprint, matplotlib.pyplot"` start-up, the
floor no build can beat. Prints times and ratios; `--json OUT` writes them.

    python benchmarks/build_time.py [--project projects/wuai-slurry.toml] [--repeat 3] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUDGET_S = 15.0


def timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--project", default=str(ROOT / "projects" / "wuai-slurry.toml"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", dest="json_out")
    a = ap.parse_args()
    exe = shutil.which("pjreport") or sys.exit("pjreport is not installed (pip install .)")
    builds, floors = [], []
    for _ in range(a.repeat):
        with tempfile.TemporaryDirectory() as out:
            builds.append(timed([exe, "build", a.project, "-o", out, "-q"]))
        floors.append(timed([sys.executable, "-c", "import weasyprint, matplotlib.pyplot"]))
    res = {
        "project": a.project, "build_s_median": statistics.median(builds), "builds_s": builds,
        "import_floor_s_median": statistics.median(floors), "budget_s": BUDGET_S,
    }
    res["ratio_build_vs_budget"] = res["build_s_median"] / BUDGET_S
    res["ratio_build_vs_import_floor"] = res["build_s_median"] / res["import_floor_s_median"]
    for k, v in res.items():
        print(f"{k:30s} {v}")
    if a.json_out:
        Path(a.json_out).write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
