"""Assemble the report context from the outcome and render HTML (and PDF)."""
from __future__ import annotations

import html
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from pjreport import __version__
from pjreport.render import envelope_figure, input_rows, normal_stress_figure, render_html, render_pdf, templates_dir


def build_date(project) -> str:
    """The report date: SOURCE_DATE_EPOCH when set (reproducible builds), else the project date."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch:
        return time.strftime("%Y-%m-%d", time.gmtime(int(epoch)))
    return project.project.date or time.strftime("%Y-%m-%d", time.gmtime())


def context(loaded, registry, outcome, results: dict) -> dict[str, Any]:
    p = loaded.model
    i = outcome.representative_index
    traces = []
    primary_face = outcome.faces[outcome.face_primary][i]
    for mid, res in outcome.faces.items():
        if res[i].trace is not None:
            traces.append(res[i].trace)
    for name in ("upper", "best", "lower"):
        t = outcome.normal["results"][name].traces.get(i)
        if t is not None:
            traces.append(t)
    if outcome.deviation.trace is not None:
        traces.append(outcome.deviation.trace)
    for res in outcome.comparators.values():
        if res.trace is not None:
            traces.append(res.trace)
    envelope_rows = []
    for name, env in outcome.envelopes.items():
        j = int(np.argmax(env["force_N"]))
        fv = env["friction_value"]
        envelope_rows.append({
            "name": name, "interface": env["interface"], "mu": fv.mu, "method": fv.method,
            "max_kN": results["envelopes"][name]["max_force_kN"], "at_m": results["envelopes"][name]["max_at_m"],
            "face_kN": results["face"]["force_kN"][j],
            "friction_kN_per_m_end": results["envelopes"][name]["friction_kN_per_m"][-1],
            "cells": fv.cells,
        })
    fig_results = dict(results, _allowable_kN=p.pipe.allowable_jacking_force / 1e3)
    face_rows = [{"id": mid, "title": registry.models["face_pressure"][mid].title,
                  "provisional": registry.models["face_pressure"][mid].provisional,
                  "pressure_kPa": results["face"]["models"][mid]["pressure_kPa"][i],
                  "force_kN": results["face"]["models"][mid]["force_kN"][i],
                  "min_support_kPa": results["face"]["models"][mid]["min_support_kPa"][i],
                  "blowout_kPa": results["face"]["models"][mid]["blowout_kPa"][i],
                  "governs": mid == outcome.face_primary}
                 for mid in outcome.faces]
    best_max = results["envelopes"]["best"]["max_force_kN"]
    comparator_rows = [{"id": cid, "title": registry.models["comparator"][cid].title, "provisional": comp["provisional"],
                        "band": band, "max_kN": mx, "ratio": (mx / best_max) if (mx is not None and best_max) else None,
                        "notes": comp["notes"]}
                       for cid, comp in results["comparators"].items() for band, mx in comp["max_force_kN"].items()]
    step = max(1, len(outcome.stations_m) // 40)
    table_idx = sorted(set(range(0, len(outcome.stations_m), step)) | {len(outcome.stations_m) - 1})
    station_rows = [{
        "x": results["stations_m"][k], "cover": results["cover_m"][k], "face": results["face"]["force_kN"][k],
        "N_best": results["normal_force"]["kN_per_m"][k], "k": results["deviation_factor"][k],
        **{f"F_{n}": results["envelopes"][n]["force_kN"][k] for n in ("upper", "best", "lower")},
    } for k in table_idx]
    sections_html = []
    for sid, section in sorted(registry.models["report_section"].items(), key=lambda kv: kv[1].order):
        fragment = section.render({"loaded": loaded, "outcome": outcome, "results": results, "registry": registry})
        if fragment:
            sections_html.append({"id": sid, "title": section.title, "html": fragment})
    return {
        "p": p, "title": p.report.title, "version": __version__, "date": build_date(p),
        "results": results, "envelope_rows": envelope_rows, "face_rows": face_rows, "comparator_rows": comparator_rows,
        "checks": results["checks"], "warnings": results["warnings"],
        "models_used": outcome.models_used, "inputs": input_rows(p, loaded.data), "traces": traces,
        "station_rows": station_rows, "rep_station": float(outcome.stations_m[i]),
        "primary_face": primary_face, "fig_envelopes": envelope_figure(fig_results),
        "fig_normal": normal_stress_figure(outcome), "raw_project": loaded.raw.decode("utf-8"),
        "short_hash": loaded.raw_sha256[:12], "provenance": results["provenance"], "plugins": registry.plugins,
        "extra_sections": sections_html, "css": (templates_dir() / "report.css").read_text(),
        "paper": p.report.paper,
    }


def render(loaded, registry, outcome, results: dict, want_pdf: bool) -> tuple[str, bytes | None]:
    ctx = context(loaded, registry, outcome, results)
    html_text = render_html(ctx)
    pdf = render_pdf(html_text, loaded.directory, [loaded.directory]) if want_pdf else None
    return html_text, pdf


def escape(s: str) -> str:
    return html.escape(s)
