#!/usr/bin/env python3
"""Benchmark: pjreport DEM engine vs LAMMPS (gran/hooke/history) on one settled bed.

Protocol (docs/dem.md, reference dem.md section 12):

1. our engine settles N polydisperse discs (radii uniform in [0.7, 1.0] mm) in a box
   (floor + two side walls) to a dense bed at rest;
2. the start state (positions, zero velocities, zero tangential history) is written as
   a LAMMPS data file (atom_style sphere) and as an engine state file;
3. both codes run ``--warmup`` steps (JIT compilation / LAMMPS setup, not timed) and
   then ``--steps`` timed steps with identical physics: LAMMPS model (full-radius
   lever arm, projected history, Coulomb cap on spring + dashpot, no normal clamp),
   same kn, kt = 2/7 kn, gamma_n, gamma_t = gamma_n/2, mu, dt, skin, gravity, walls,
   NO local damping;
4. pjreport is timed with 1 and 2 numba threads, LAMMPS with ``mpirun -np 1`` and 2;
5. parity: total kinetic energy, mean coordination (disc-disc contacts), total wall
   reaction / weight after the run.

Usage::

    PYTHONPATH=src:plugins python benchmarks/dem_vs_lammps.py --json out.json
    PYTHONPATH=src:plugins python benchmarks/dem_vs_lammps.py --quick
    PYTHONPATH=src:plugins python benchmarks/dem_vs_lammps.py --scaling --json s.json

Progress goes to stderr (rich); the summary to stdout.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT / "src", ROOT / "plugins"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from pjreport_dem.engine import Simulation  # noqa: E402
from pjreport_dem.engine import state as S  # noqa: E402

err = Console(stderr=True)

# physics of the benchmark (SI, per unit thickness)
R0 = 1.0e-3
RHO = 2650.0
KN = 1.0e6
KT = KN * 2.0 / 7.0
MU = 0.5
GAMMA_N = 5000.0          # 1/s (LAMMPS units); zeta ~ 0.11 for the smallest pair
GAMMA_T = GAMMA_N / 2.0
G = 9.81
SKIN = 0.1 * R0


def timestep() -> float:
    """t_c/50 for the smallest pair (r = 0.7 R0), damped contact time."""
    m = RHO * math.pi * (0.7 * R0) ** 2
    meff = m / 2
    w0 = math.sqrt(KN / meff)
    wd = math.sqrt(w0 * w0 - (GAMMA_N / 2) ** 2)
    return math.pi / wd / 50.0


def progress_bar():
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                    TimeElapsedColumn(), TimeRemainingColumn(), console=err, transient=False)


def new_sim(local_damping: float, gravity: float) -> Simulation:
    return Simulation(kn=KN, ks=KT, mu=MU, gamma_n=GAMMA_N, gamma_t=GAMMA_T, model="lammps",
                      local_damping=local_damping, gravity=(0.0, -gravity), skin=SKIN,
                      dt=timestep())


def lattice(n: int, seed: int, ncol: int | None = None):
    """Discs on a hexagonal grid (pitch 2 R0, odd rows shifted by R0), each row
    stacked so that every disc rests on the higher of its two supports below: a
    dense, nearly settled start (row 0 on the floor)."""
    rng = np.random.default_rng(seed)
    ncol = ncol or int(math.sqrt(2 * n))
    nrow = -(-n // ncol)
    sp = 2.0 * R0
    r = rng.uniform(0.7, 1.0, nrow * ncol) * R0
    x = np.empty(nrow * ncol)
    y = np.empty(nrow * ncol)
    for j in range(nrow):
        for i in range(ncol):
            k = j * ncol + i
            x[k] = (i + 0.5 * (j % 2)) * sp + 1.05 * R0
            if j == 0:
                y[k] = r[k] * 1.0001
                continue
            best = 0.0
            for ib in ((i, i + 1) if j % 2 else (i - 1, i)):
                if 0 <= ib < ncol:
                    kb = (j - 1) * ncol + ib
                    dx = x[k] - x[kb]
                    best = max(best, y[kb] + math.sqrt((r[k] + r[kb]) ** 2 - dx * dx) * 1.0001)
            y[k] = best
    width = (ncol + 0.5) * sp + 1.1 * R0
    return x[:n], y[:n], r[:n], width


def add_box(sim: Simulation, width: float, height: float = 10.0) -> None:
    sim.add_wall((0.0, 0.0), (width, 0.0))            # floor, normal +y
    sim.add_wall((width, 0.0), (width, height))       # right, normal -x
    sim.add_wall((0.0, height), (0.0, 0.0))           # left, normal +x


def settle(n: int, seed: int = 1, steps1: int = 25000, steps2: int = 25000, ncol=None) -> tuple[Simulation, float]:
    """Settle ``n`` discs: 1 g with contact dashpots only (discs roll into their
    pockets), then 1 g with local damping 0.7 until at rest."""
    x, y, r, width = lattice(n, seed, ncol)
    sim = new_sim(0.0, G)
    sim.add_discs(x, y, r, RHO)
    add_box(sim, width)
    with progress_bar() as pb:
        t = pb.add_task(f"settle {n} discs (no local damping)", total=steps1)
        sim.run(steps1, chunk=2500, progress=lambda d: pb.update(t, completed=d))
        sim.prm[S.P_GY] = -G
        sim.prm[S.P_ALPHA] = 0.7
        t2 = pb.add_task(f"settle {n} discs (1 g, local damping 0.7)", total=steps2)
        sim.run(steps2, chunk=2500, progress=lambda d: pb.update(t2, completed=d))
    return sim, width


def start_state(sim: Simulation) -> Simulation:
    """Zero velocities and tangential history, local damping off: the common start."""
    P = sim.P
    P.vx[:] = 0.0
    P.vy[:] = 0.0
    P.w[:] = 0.0
    sim.reset_history()
    sim.prm[S.P_ALPHA] = 0.0
    sim.prm[S.P_GY] = -G
    sim.ip[S.I_VALID] = 0
    return sim


def write_lammps_data(sim: Simulation, width: float, path: Path) -> tuple[float, float]:
    P = sim.P
    order = np.argsort(P.pid)
    ytop = float((P.y + P.r).max())
    box = (-0.01, width + 0.01, -0.01, ytop * 2.0 + 0.02)
    with open(path, "w") as f:
        f.write("pjreport DEM bed (atom_style sphere; mass fixed by set density/disc)\n\n")
        f.write(f"{sim.n_particles} atoms\n1 atom types\n\n")
        f.write(f"{box[0]:.17g} {box[1]:.17g} xlo xhi\n{box[2]:.17g} {box[3]:.17g} ylo yhi\n")
        f.write("-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n")
        for q, k in enumerate(order):
            f.write(f"{q + 1} 1 {2 * P.r[k]:.17g} {RHO:.17g} {P.x[k]:.17g} {P.y[k]:.17g} 0\n")
    return box[1], box[3]


LAMMPS_IN = """# generated by benchmarks/dem_vs_lammps.py
units           si
dimension       2
atom_style      sphere
boundary        f f p
comm_modify     vel yes
read_data       {data}
set             group all density/disc {rho}
pair_style      gran/hooke/history {kn} {kt} {gn} {gt} {mu} 1
pair_coeff      * *
neighbor        {skin} bin
neigh_modify    delay 0 every 1 check yes
timestep        {dt}
fix             integ all nve/sphere disc
fix             grav all gravity {g} vector 0 -1 0
fix             wallx all wall/gran hooke/history {kn} {kt} {gn} {gt} {mu} 1 xplane 0.0 {width}
fix             wally all wall/gran hooke/history {kn} {kt} {gn} {gt} {mu} 1 yplane 0.0 NULL
fix             e2d all enforce2d
compute         cont all contact/atom
compute         zavg all reduce ave c_cont
compute         fsum all reduce sum fy
compute         erot all erotate/sphere
variable        etot equal ke+c_erot
thermo_style    custom step atoms ke c_erot c_zavg c_fsum
thermo_modify   norm no
thermo          10000
run             {warmup}
run             {steps}
print           "PARITY ke=$(v_etot:%.10e) z=$(c_zavg:%.10e) fsum=$(c_fsum:%.10e)"
"""


def run_lammps(data: Path, width: float, nproc: int, warmup: int, steps: int, workdir: Path) -> dict:
    lmp = shutil.which("lmp") or shutil.which("lmp_serial")
    if lmp is None:
        raise SystemExit("LAMMPS binary (lmp) not found")
    inp = workdir / "in.bench"
    inp.write_text(LAMMPS_IN.format(data=data, rho=RHO, kn=KN, kt=KT, gn=GAMMA_N, gt=GAMMA_T, mu=MU,
                                    skin=SKIN, dt=repr(timestep()), g=G, width=repr(width),
                                    warmup=warmup, steps=steps))
    log = workdir / f"log.np{nproc}"
    cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nproc), "--bind-to", "core",
           lmp, "-in", str(inp), "-log", str(log), "-screen", "none", "-nocite"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    with err.status(f"LAMMPS, {nproc} MPI rank(s), {warmup} + {steps} steps ..."):
        proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    text = log.read_text() if log.exists() else ""
    if proc.returncode != 0:
        raise SystemExit(f"LAMMPS failed ({proc.returncode}):\n{proc.stderr[-2000:]}\n{text[-2000:]}")
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    lt, _, nst, nat = loops[-1]
    m = re.search(r"^PARITY ke=(\S+) z=(\S+) fsum=(\S+)", text, re.M)
    dang = re.findall(r"Dangerous builds = (\d+)", text)
    cpu_pct = re.findall(r"([0-9.]+)% CPU use with", text)
    nbuild = re.findall(r"Neighbor list builds = (\d+)", text)
    return {"loop_time_s": float(lt), "steps": int(nst), "atoms": int(nat),
            "particle_steps_per_s": int(nat) * int(nst) / float(lt),
            "ke": float(m.group(1)), "mean_coordination": float(m.group(2)), "fsum_y": float(m.group(3)),
            "dangerous_builds": int(dang[-1]) if dang else None,
            "cpu_use_pct": float(cpu_pct[-1]) if cpu_pct else None,
            "neighbor_builds": int(nbuild[-1]) if nbuild else None, "wall_s": wall}


def run_pjreport(state: Path, threads: int, warmup: int, steps: int) -> dict:
    import numba
    sim = Simulation.load(state)
    with progress_bar() as pb:
        t = pb.add_task(f"pjreport warm-up ({threads} thread(s))", total=warmup)
        sim.run(warmup, threads=threads, chunk=max(1, warmup // 4), progress=lambda d: pb.update(t, completed=d))
        rb0 = sim.n_rebuilds
        t = pb.add_task(f"pjreport timed ({threads} thread(s))", total=steps)
        chunk = max(1000, steps // 20)
        t0 = time.perf_counter()
        c0 = time.process_time()
        sim.run(steps, threads=threads, chunk=chunk, progress=lambda d: pb.update(t, completed=d))
        el = time.perf_counter() - t0
        cpu = time.process_time() - c0
    n = sim.n_particles
    weight = float(sim.P.m.sum() * G)
    wall_y = float(sum(sim.wall_force(w)[1] for w in range(sim.n_walls)))
    floor_y = float(sim.wall_force(0)[1])
    z = sim.coordination_numbers()
    return {"threads": threads, "time_s": el, "cpu_s": cpu, "cpu_use_pct": 100 * cpu / el,
            "steps": steps, "particles": n,
            "particle_steps_per_s": n * steps / el, "rebuilds": sim.n_rebuilds - rb0,
            "ke": sim.kinetic_energy, "mean_coordination": float(z.mean()),
            "wall_reaction_over_weight": -wall_y / weight, "floor_reaction_over_weight": -floor_y / weight,
            "n_contacts": int(z.sum() // 2), "threading_layer": numba.threading_layer(),
            "numba": numba.__version__}


COMPILE_SNIPPET = r"""
import sys, time
sys.path[:0] = [{src!r}, {plugins!r}]
t0 = time.perf_counter()
from pjreport_dem.engine import Simulation
sim = Simulation(kn=1e6, ks=3e5, mu=0.5, gamma_n=100.0, dt=1e-6, model="lammps")
sim.add_discs([0.0, 0.0021], [0.0011, 0.0011], [1e-3, 1e-3], 2650.0)
sim.add_wall((-1.0, 0.0), (1.0, 0.0))
if {full}:  # a clump and a bond: their kernels compile only for models that have them
    sim.add_clump([0.0, 0.0012], [0.005, 0.005], [1e-3, 1e-3], 2650.0)
    sim.add_parallel_bond(0, 1, kn=1e10, ks=1e10, tensile_strength=1e15, cohesion=1e15)
t1 = time.perf_counter()
c1 = time.process_time()
sim.run(10, threads={threads})  # 1: the serial driver; 2: the prange passes
t2 = time.perf_counter()
print(t1 - t0, t2 - t1, time.process_time() - c1)
"""


def compile_time() -> dict:
    """First-call compile time with an empty numba cache (subprocess), and the
    load-from-cache time of a second process.  1 thread (the default for a tiny model:
    the serial driver), with clumps + bonds, and 2 threads (the prange passes): each
    configuration compiles only its own variant."""
    def first_call(full: bool, cache_dir: str, threads: int = 1) -> list[float]:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
        code = COMPILE_SNIPPET.format(src=str(ROOT / "src"), plugins=str(ROOT / "plugins"), full=full,
                                      threads=threads)
        with err.status("measuring numba first-call compile time ..."):
            p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
        if p.returncode != 0:
            raise SystemExit(p.stderr)
        return [float(v) for v in p.stdout.split()]

    with tempfile.TemporaryDirectory() as d:
        out = [first_call(False, d), first_call(False, d)]     # empty cache, then from it
    with tempfile.TemporaryDirectory() as d:
        out.append(first_call(True, d))                        # empty cache, clumps + bonds
    with tempfile.TemporaryDirectory() as d:
        out.append(first_call(False, d, threads=2))            # empty cache, the prange variant
    # wall time and CPU time (the latter is robust to a shared, overloaded machine)
    return {"first_call_compile_s": out[0][1], "first_call_compile_cpu_s": out[0][2],
            "import_s": out[0][0], "cached_first_call_s": out[1][1],
            "first_call_compile_with_clumps_bonds_s": out[2][1],
            "first_call_compile_with_clumps_bonds_cpu_s": out[2][2],
            "first_call_compile_2threads_s": out[3][1], "first_call_compile_2threads_cpu_s": out[3][2],
            "loadavg_1min": os.getloadavg()[0]}


def parity(a: dict, b: dict, weight_ref: float | None = None) -> dict:
    def rel(u, v):
        return abs(u - v) / max(abs(u), abs(v), 1e-300)
    return {"ke_rel_diff": rel(a["ke"], b["ke"]),
            "coordination_rel_diff": rel(a["mean_coordination"], b["mean_coordination"]),
            "reaction_rel_diff": rel(a["wall_reaction_over_weight"], b["wall_reaction_over_weight"])}


def benchmark(args) -> dict:
    n, steps, warmup = args.n, args.steps, args.warmup
    work = Path(args.workdir or tempfile.mkdtemp(prefix="dem_bench_"))
    work.mkdir(parents=True, exist_ok=True)
    comp = {} if args.skip_compile else compile_time()
    if comp:
        err.print(f"first-call compile time (empty cache): {comp['first_call_compile_s']:.1f} s wall, "
              f"{comp['first_call_compile_cpu_s']:.1f} s CPU; from cache {comp['cached_first_call_s']:.2f} s")
    sim, width = settled_bed(work, n, args)
    zb = sim.coordination_numbers()
    err.print(f"settled bed: N={sim.n_particles}, mean coordination {zb.mean():.2f}, KE {sim.kinetic_energy:.3g} J/m")
    start = start_state(sim)
    state = work / f"start_{n}.npz"
    start.save(state)
    data = work / f"bed_{n}.data"
    write_lammps_data(start, width, data)

    res = {"n_particles": n, "steps": steps, "warmup_steps": warmup, "dt": timestep(),
           "params": {"kn": KN, "kt": KT, "gamma_n": GAMMA_N, "gamma_t": GAMMA_T, "mu": MU, "skin": SKIN,
                      "g": G, "rho": RHO, "radii_mm": [0.7, 1.0], "local_damping": 0.0,
                      "model": "lammps gran/hooke/history parity"},
           "bed_mean_coordination_before": float(zb.mean()), "compile": comp}
    weight = float(start.P.m.sum() * G)
    # interleaved repeats, best of each: the machine may be shared, and neighbouring
    # measurements see similar background load (recorded as the 1-min load average)
    best: dict = {}
    runs: dict = {"pjreport_t1": [], "lammps_np1": [], "pjreport_t2": [], "lammps_np2": []}
    for rep in range(args.repeat):
        for key in runs:
            load0 = os.getloadavg()[0]
            if key.startswith("pjreport"):
                r = run_pjreport(state, int(key[-1]), warmup, steps)
            else:
                r = run_lammps(data, width, int(key[-1]), warmup, steps, work)
            r["loadavg_1min_before"] = load0
            r["loadavg_1min_after"] = os.getloadavg()[0]
            runs[key].append(r)
            (work / "partial.json").write_text(json.dumps(runs, indent=2, default=float))
            err.print(f"{key}: {r['particle_steps_per_s']:.4g} particle-steps/s (load {load0:.1f})")
            if key not in best or r["particle_steps_per_s"] > best[key]["particle_steps_per_s"]:
                best[key] = r
    res.update(best)
    res["all_runs_particle_steps_per_s"] = {k: [r["particle_steps_per_s"] for r in v] for k, v in runs.items()}
    for k in ("lammps_np1", "lammps_np2"):
        L = res[k]
        # sum of f over atoms = wall forces + gravity  ->  wall reaction = fsum + weight
        L["wall_reaction_over_weight"] = (L["fsum_y"] + weight) / weight
    p1 = res["pjreport_t1"]["particle_steps_per_s"]
    p2 = res["pjreport_t2"]["particle_steps_per_s"]
    l1 = res["lammps_np1"]["particle_steps_per_s"]
    l2 = res["lammps_np2"]["particle_steps_per_s"]
    res["ratio_t1_vs_lammps_np1"] = p1 / l1
    res["ratio_t2_vs_lammps_np1"] = p2 / l1
    res["ratio_t2_vs_lammps_np2"] = p2 / l2
    res["parity_t1_vs_np1"] = parity(res["pjreport_t1"], res["lammps_np1"])
    res["parity_t2_vs_np2"] = parity(res["pjreport_t2"], res["lammps_np2"])
    res["targets"] = {"t1_vs_np1>=1.0": res["ratio_t1_vs_lammps_np1"] >= 1.0,
                      "t2_vs_np1>=1.6": res["ratio_t2_vs_lammps_np1"] >= 1.6,
                      "t2_vs_np2>=1.0": res["ratio_t2_vs_lammps_np2"] >= 1.0}
    res["workdir"] = str(work)
    return res


def settled_bed(work: Path, n: int, args, ncol: int | None = None) -> tuple[Simulation, float]:
    """The bed of ``n`` discs settled by :func:`settle` (``ncol`` lattice columns),
    kept in ``work`` and reused unless ``--resettle``."""
    tag = f"bed_{n}" if ncol is None else f"bed_{n}_ncol{ncol}"
    bed = work / f"{tag}.npz"
    meta = work / f"{tag}.json"
    if bed.exists() and meta.exists() and not args.resettle:
        return Simulation.load(bed), json.loads(meta.read_text())["width"]
    sim, width = settle(n, steps1=args.settle_steps, steps2=args.settle_steps, ncol=ncol)
    sim.save(bed)
    meta.write_text(json.dumps({"width": width}))
    return sim, width


def scaling(args) -> dict:
    """Time per particle-step vs N.  The settled 20,000-disc benchmark bed (settled
    here if absent) is tiled side by side (1, 4, 10 copies: 20k, 80k, 200k discs); a
    fraction (a quarter: 5,000 discs) is a bed of the same height and that fraction of
    the width, settled on its own by the same protocol.  (It used to be cut out of the
    20k bed: the cut face then had nothing to lean on and slumped towards the new
    wall throughout the timed window -- 20x the kinetic energy per disc of the other
    beds, lower coordination, 3x the list rebuilds: a different, agitated system.)
    The seams are healed by 2,000 damped steps, then the undamped bed (gravity on,
    same physics as the LAMMPS comparison) is timed."""
    work = Path(args.workdir or tempfile.mkdtemp(prefix="dem_scal_"))
    work.mkdir(parents=True, exist_ok=True)
    n0 = 5000 if args.quick else 20000
    ncol0 = int(math.sqrt(2 * n0))  # lattice() default
    tile, width = settled_bed(work, n0, args)
    P = tile.P
    out = {"base_bed_particles": n0, "rows": []}
    for k in args.tiles:
        sim = new_sim(0.0, G)
        if k < 1:
            part, pwidth = settled_bed(work, int(round(k * n0)), args, ncol=int(round(k * ncol0)))
            sim.add_discs(part.P.x, part.P.y, part.P.r, RHO)
            add_box(sim, pwidth)
            bed_kind = f"settled on its own ({int(round(k * ncol0))} of {ncol0} columns)"
        else:
            k = int(k)
            xs = np.concatenate([P.x + q * width for q in range(k)])
            sim.add_discs(xs, np.tile(P.y, k), np.tile(P.r, k), RHO)
            add_box(sim, k * width)
            bed_kind = f"{n0}-disc bed tiled x{k}"
        sim.prm[S.P_ALPHA] = 0.7
        sim.run(args.heal_steps, threads=args.threads)          # heal cuts and seams
        start_state(sim)
        # the bed re-settles after the history reset (slip, many rebuilds): time the
        # same later window for every size
        sim.run(max(args.warmup, args.scaling_warmup), threads=args.threads)
        steps = args.steps
        rb0 = sim.n_rebuilds
        with progress_bar() as pb:
            t = pb.add_task(f"scaling N={sim.n_particles}", total=steps)
            t0 = time.perf_counter()
            c0 = time.process_time()
            load0 = os.getloadavg()[0]
            sim.run(steps, threads=args.threads, chunk=max(100, steps // 10),
                    progress=lambda d: pb.update(t, completed=d))
            el = time.perf_counter() - t0
            cpu = time.process_time() - c0
        z = sim.coordination_numbers()
        row = {"particles": sim.n_particles, "bed": bed_kind, "steps": steps, "time_s": el, "cpu_s": cpu,
               "ns_per_particle_step": el / (sim.n_particles * steps) * 1e9,
               "cpu_ns_per_particle_step": cpu / (sim.n_particles * steps) * 1e9,
               "particle_steps_per_s": sim.n_particles * steps / el,
               "mean_coordination": float(z.mean()), "threads": args.threads,
               "rebuilds": sim.n_rebuilds, "rebuilds_timed": sim.n_rebuilds - rb0,
               "steps_per_rebuild": steps / max(1, sim.n_rebuilds - rb0),
               "wall_contacts_per_particle": len(sim.wall_contacts()["i"]) / sim.n_particles,
               "loadavg_1min_before": load0}
        err.print(row)
        out["rows"].append(row)
    for key in ("ns_per_particle_step", "cpu_ns_per_particle_step"):
        t = [r[key] for r in out["rows"]]
        out[f"max_over_min_{key}"] = max(t) / min(t)
    out["flat_within_20pct_wall"] = out["max_over_min_ns_per_particle_step"] <= 1.2
    out["flat_within_20pct_cpu"] = out["max_over_min_cpu_ns_per_particle_step"] <= 1.2
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=20000, help="number of discs (default 20000)")
    ap.add_argument("--steps", type=int, default=20000, help="timed steps (default 20000)")
    ap.add_argument("--warmup", type=int, default=500, help="untimed warm-up steps (default 500)")
    ap.add_argument("--settle-steps", type=int, default=25000, help="steps per settling stage")
    ap.add_argument("--quick", action="store_true", help="small run: 5000 discs, 5000 steps")
    ap.add_argument("--scaling", action="store_true", help="time per particle-step vs N (5k..200k)")
    ap.add_argument("--tiles", type=float, nargs="+", default=[0.25, 1, 4, 10],
                    help="--scaling: fractions/multiples of the 20k bed (default 0.25 1 4 10)")
    ap.add_argument("--heal-steps", type=int, default=2000, help="--scaling: damped steps before timing")
    ap.add_argument("--scaling-warmup", type=int, default=2000,
                    help="--scaling: untimed undamped steps after the history reset (default 2000)")
    ap.add_argument("--threads", type=int, default=1, help="threads for --scaling")
    ap.add_argument("--workdir", help="keep beds, data files and LAMMPS logs here")
    ap.add_argument("--resettle", action="store_true", help="ignore a cached settled bed")
    ap.add_argument("--skip-compile", action="store_true", help="do not measure the cold compile time")
    ap.add_argument("--compile-only", action="store_true", help="only measure the first-call compile time")
    ap.add_argument("--repeat", type=int, default=1, help="interleaved repetitions; best of each is reported")
    ap.add_argument("--json", help="write the results as JSON to this file")
    args = ap.parse_args(argv)
    if args.quick:
        args.n, args.steps, args.settle_steps = 5000, 5000, 15000
        if args.scaling:
            args.tiles, args.steps = [0.25, 1, 4], 1000
    if args.compile_only:
        res = compile_time()
    else:
        res = scaling(args) if args.scaling else benchmark(args)
    text = json.dumps(res, indent=2, default=float)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
