"""Intermediate jacking stations (IJS): first position, spacing and number (domain reference 7).

    f'  = max over the drive of (k_alpha mu N' + W sin(atan(slope)))     friction rate, N/m
    L_1 = (eta_t F_allow - F_face) / f'                                   first IJS, behind the face
    s   = eta_t min(F_allow, C_IJS) / f'                                  spacing
    n   = ceil((L - L_1) / s)  if L > L_1, else 0;  positions L_1 + k s, k = 0..n-1

Positions are distances behind the face, i.e. the jacked length at which each station
must be in the string; they go to results.json ``ijs`` and onto the envelope figure.
F_face is the largest governing face force; the largest rate makes the spacing
conservative on a non-uniform drive. eta_t < 1 keeps a restart reserve; its default is
pjreport's ELEVATED threshold 0.85 ([checks] ijs_target_utilisation). The IJS capacity
C_IJS enters only if given ([checks] ijs_capacity). [reconstruction]: provisional.
Status INFO when stations are needed, OK when none, EXCEEDS when the face force alone
exceeds eta_t F_allow.
"""
from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict

from pjreport import hookimpl
from pjreport.contracts import CheckResult
from pjreport_checks.settings import DEFAULT_TARGET, settings_of


class Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def plan(L: float, F_face: float, rate: float, F_allow: float, eta_t: float, C_ijs: float | None) -> dict:
    """Domain 7 formulas: first position, spacing, count and positions (SI)."""
    L1 = (eta_t * F_allow - F_face) / rate
    limit = min(F_allow, C_ijs) if C_ijs is not None else F_allow
    s = eta_t * limit / rate
    n = math.ceil((L - L1) / s - 1e-12) if L > L1 > 0 else 0
    return {"first_m": L1, "spacing_m": s, "count": n, "positions_m": [L1 + k * s for k in range(n)]}


def _r(x: float) -> float:
    return float(f"{x:.6g}")


class IntermediateJackingStations:
    id = "ijs"
    version = "1.0.0"
    title = "Intermediate jacking stations"
    provenance = "design notes, domain reference 7 (L1, spacing, count) [reconstruction]"
    provisional = True
    Options = Options

    def check(self, results, sections, options):
        cfg = settings_of(results)
        eta_t = cfg.ijs_target_utilisation or DEFAULT_TARGET
        F_allow = results["inputs"]["allowable_jacking_force_N"]
        x = np.asarray(results["stations_m"])
        L = float(x[-1])
        F_face = float(np.max(results["face_force_N"]))
        w_g = np.array([s.pipe_weight_N_per_m * math.sin(math.atan(s.slope)) for s in sections])
        out = []
        for env in ("upper", "best"):
            e = results["envelopes"][env]
            rate = float(np.max(e["friction_N_per_m"] + w_g))
            if rate <= 0:
                continue
            pl = plan(L, F_face, rate, F_allow, eta_t, cfg.ijs_capacity)
            over = np.flatnonzero(e["force_N"] > eta_t * F_allow)
            reach = f"; the envelope itself reaches eta_t F_allow at {x[over[0]]:.1f} m" if over.size else ""
            defaults = [] if cfg.ijs_target_utilisation else [f"eta_t = {DEFAULT_TARGET} (default)"]
            if pl["first_m"] <= 0:
                status, note = "EXCEEDS", f"face force {F_face / 1e3:.0f} kN alone exceeds eta_t F_allow: IJS cannot help"
            elif pl["count"] == 0:
                status, note = "OK", "no intermediate station needed"
            else:
                status = "INFO"
                note = (f"{pl['count']} IJS: first {pl['first_m']:.1f} m behind the face, spacing {pl['spacing_m']:.1f} m "
                        f"(f' = {rate / 1e3:.1f} kN/m)")
            note = "; ".join([note + reach, *defaults])
            data = {"envelope": env, "first_m": _r(pl["first_m"]), "spacing_m": _r(pl["spacing_m"]), "count": pl["count"],
                    "positions_m": [_r(p) for p in pl["positions_m"]], "rate_kN_per_m": _r(rate / 1e3),
                    "face_kN": _r(F_face / 1e3), "target_utilisation": eta_t,
                    "ijs_capacity_kN": _r(cfg.ijs_capacity / 1e3) if cfg.ijs_capacity else None}
            out.append(CheckResult(
                id=f"ijs_{env}", title=f"Intermediate jacking stations ({env} envelope)", demand=L,
                capacity=max(pl["first_m"], 0.0), unit="m",
                utilisation=L / pl["first_m"] if pl["first_m"] > 0 else None, status=status,
                clause="domain ref. 7", note=note, envelope=env,
                location_m=pl["first_m"] if pl["count"] else None, data={"ijs": data}))
        return out


MODEL = IntermediateJackingStations()


@hookimpl
def pjreport_check_models():
    return [MODEL]
