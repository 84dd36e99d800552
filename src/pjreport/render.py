"""Rendering: one jinja2 template (autoescaped) -> self-contained HTML -> PDF by WeasyPrint.

Figures are matplotlib SVG inlined in the HTML (fixed hash salt, no date), so the
HTML has no external URL and the PDF is reproducible. WeasyPrint gets a URL fetcher
that serves only ``data:`` URLs and files under the package templates and the
project directory; anything else (http, https, other paths) fails the build with
exit code 3 instead of being dropped silently.
"""
from __future__ import annotations

import html
import io
import math
import os
import re

import numpy as np
from pathlib import Path
from typing import Any

from markupsafe import Markup

from pjreport.errors import InputError

GREEK = {
    "alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "Delta": "Δ", "epsilon": "ε", "eta": "η",
    "theta": "θ", "kappa": "κ", "mu": "μ", "pi": "π", "sigma": "σ", "tau": "τ", "phi": "φ", "omega": "ω",
}
_GREEK_RE = re.compile(r"\b(" + "|".join(sorted(GREEK, key=len, reverse=True)) + r")(?=\b|_|')")
_SUB_RE = re.compile(r"_(\{[^}]*\}|[A-Za-z0-9,]+)")
_SUP_RE = re.compile(r"\^(\{[^}]*\}|[-A-Za-z0-9.]+)")


def templates_dir() -> Path:
    """Templates ship inside the wheel (pjreport/templates); in a source checkout they are at the top level."""
    here = Path(__file__).resolve().parent
    for cand in (here / "templates", here.parents[1] / "templates"):
        if (cand / "report.html.j2").is_file():
            return cand
    raise InputError("report templates not found (broken installation)")


def mathfmt(text: str) -> Markup:
    """Light equation markup -> HTML: Greek names, x_sub, x^sup, braces group."""
    s = html.escape(str(text), quote=False)
    s = _GREEK_RE.sub(lambda m: GREEK[m.group(1)], s)
    s = _SUB_RE.sub(lambda m: f"<sub>{m.group(1).strip('{}')}</sub>", s)
    s = _SUP_RE.sub(lambda m: f"<sup>{m.group(1).strip('{}')}</sup>", s)
    s = s.replace(" x ", " × ")
    return Markup(s)


def num(x: Any, digits: int = 3) -> str:
    """Engineering display: 3 significant digits, thousands separated by a thin space."""
    if x is None:
        return "–"
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(x):
        return "–"
    if x == 0:
        return "0"
    mag = math.floor(math.log10(abs(x)))
    decimals = max(0, digits - 1 - mag)
    s = f"{x:,.{decimals}f}"
    return s.replace(",", "\u2009")


def jinja_env():
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        autoescape=jinja2.select_autoescape(enabled_extensions=("html", "j2"), default=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True, lstrip_blocks=True,
    )
    env.filters["math"] = mathfmt
    env.filters["num"] = num
    return env


# ------------------------------------------------------------------------ figures
def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    matplotlib.rcParams.update({
        "svg.hashsalt": "pjreport", "svg.fonttype": "none", "font.size": 9, "axes.grid": True,
        "grid.alpha": 0.3, "figure.dpi": 100, "axes.spines.top": False, "axes.spines.right": False,
    })
    return plt


def svg_of(fig) -> Markup:
    buf = io.StringIO()
    fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None}, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    svg = buf.getvalue()
    svg = svg[svg.index("<svg"):]  # drop the XML prolog and doctype for inlining
    return Markup(svg)


COLORS = {"upper": "#c0392b", "best": "#1f5fa8", "lower": "#27864a"}


def envelope_figure(results: dict) -> Markup:
    plt = _mpl()
    x = results["stations_m"]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.2, 6.0), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    for name, env in results["envelopes"].items():
        ax.plot(x, env["force_kN"], color=COLORS[name], lw=1.8,
                label=f"{name} ({env['interface']})")
    band_style = {"low": (0, (1, 2)), "base": "--", "high": "-.", "lubricated": (0, (1, 4)), "restart": (0, (5, 1, 1, 1))}
    for k, (cid, comp) in enumerate(results.get("comparators", {}).items()):
        color = plt.get_cmap("tab10")((k + 3) % 10)  # one colour per comparator, one dash per band
        for band, vals in comp["force_kN"].items():
            ax.plot(x, vals, lw=0.9, ls=band_style.get(band, "--"), color=color, label=f"comparison: {cid} ({band})")
    for name, ijs in results.get("ijs", {}).items():
        pos = ijs.get("positions_m") or []
        if pos:  # jacked length at which each intermediate station must be in the string
            y = np.interp(pos, x, results["envelopes"][name]["force_kN"])
            ax.plot(pos, y, ls="none", marker="v", ms=6, color=COLORS.get(name, "k"), label=f"IJS needed ({name})")
    allow = results["_allowable_kN"]
    ax.axhline(allow, color="k", lw=0.8, ls=":", label="allowable pipe force")
    top = 1.5 * max(allow, max(max(v for v in env["force_kN"] if v is not None) for env in results["envelopes"].values()))
    if ax.get_ylim()[1] > top:  # a comparison far above the envelopes would flatten them
        ax.set_ylim(top=top)
        ax.text(0.99, 0.98, "comparisons clipped: see the comparator table", transform=ax.transAxes,
                ha="right", va="top", fontsize=7, color="#555")
    ax.set_ylabel("Jacking force [kN]")
    if len(ax.get_legend_handles_labels()[1]) > 8:  # many comparisons: legend beside the axes
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    else:
        ax.legend(fontsize=7, loc="upper left", frameon=False)
    ax.set_title("Jacking force envelopes", fontsize=10)
    ax2.plot(x, results["face"]["force_kN"], color="#555", lw=1.4, label=f"face ({results['face']['model']})")
    for name, env in results["envelopes"].items():
        ax2.plot(x, env["friction_kN"], color=COLORS[name], lw=1.0, ls="-.", label=f"friction, {name}")
    grad = results["envelopes"].get("best", {}).get("gradient_kN")
    if grad is not None and any(g for g in grad):
        ax2.plot(x, grad, color="#8e44ad", lw=1.0, ls=":", label="pipe weight along gradient")
    ax2.set_xlabel("Drive length [m]")
    ax2.set_ylabel("Component [kN]")
    ax2.legend(fontsize=7, loc="upper left", frameon=False)
    return svg_of(fig)


def normal_stress_figure(outcome) -> Markup | None:
    res = outcome.normal["results"]["best"]
    if not res.distributions:
        return None
    i = max(res.distributions)
    d = res.distributions[i]
    plt = _mpl()
    fig = plt.figure(figsize=(3.6, 3.6))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.plot(d["angle_rad"], d["stress_Pa"] / 1e3, color=COLORS["best"])
    ax.set_title(f"Normal stress on the pipe [kPa]\nat {outcome.stations_m[i]:.1f} m (best)", fontsize=9)
    return svg_of(fig)


# ------------------------------------------------------------------------ inputs echo
def input_rows(model, raw_data: dict) -> list[dict[str, Any]]:
    """Every scalar input: key path, description, displayed value and unit, source (file or default)."""
    from pydantic import BaseModel

    from pjreport.units import DISPLAY, Dimension

    rows: list[dict[str, Any]] = []

    def walk(obj: BaseModel, path: str, raw: Any):
        for name, info in type(obj).model_fields.items():
            key = info.alias or name
            value = getattr(obj, name)
            sub = f"{path}.{key}" if path else key
            raw_sub = raw.get(key) if isinstance(raw, dict) else None
            given = isinstance(raw, dict) and key in raw
            if isinstance(value, BaseModel):
                walk(value, sub, raw_sub)
                continue
            if isinstance(value, list) and value and isinstance(value[0], BaseModel):
                for i, item in enumerate(value):
                    walk(item, f"{sub}[{i}]", raw_sub[i] if isinstance(raw_sub, list) and i < len(raw_sub) else None)
                continue
            dim = next((m for m in info.metadata if isinstance(m, Dimension)), None)
            if dim is None:
                for m in (info.annotation, ):
                    for arg in getattr(m, "__args__", ()) or ():
                        meta = getattr(arg, "__metadata__", ())
                        dim = dim or next((x for x in meta if isinstance(x, Dimension)), None)
            if dim is not None and isinstance(value, float):
                scale, unit = DISPLAY[dim.name]
                shown = num(value * scale, 4)
            else:
                unit, shown = "", ("–" if value in (None, "", []) else str(value))
            desc = (info.description or "").split(" [")[0]
            rows.append({"key": sub, "description": desc, "value": shown, "unit": unit,
                         "source": "project file" if given else "default"})

    walk(model, "", raw_data)
    return rows


# ------------------------------------------------------------------------ PDF
class RestrictedFetcher:
    """WeasyPrint URL fetcher: data: URLs and files under ``roots`` only."""

    def __init__(self, roots: list[Path]):
        self.roots = [r.resolve() for r in roots]

    def make(self):
        from weasyprint.urls import FatalURLFetchingError, URLFetcher

        roots = self.roots

        class _Fetcher(URLFetcher):
            def fetch(self, url, headers=None):
                if url.startswith("data:"):
                    return super().fetch(url, headers)
                if url.startswith("file://"):
                    from urllib.parse import unquote, urlparse

                    path = Path(unquote(urlparse(url).path)).resolve()
                    if any(path.is_relative_to(r) for r in roots) and path.is_file():
                        return super().fetch(url, headers)
                    raise FatalURLFetchingError(f"asset not found or outside the allowed folders: {path}")
                raise FatalURLFetchingError(f"network URL refused: {url}")

        return _Fetcher()


def render_pdf(html_text: str, base_dir: Path, allowed: list[Path]) -> bytes:
    import weasyprint
    from weasyprint.urls import FatalURLFetchingError

    fetcher = RestrictedFetcher([templates_dir(), *allowed]).make()
    try:
        doc = weasyprint.HTML(string=html_text, base_url=str(base_dir) + os.sep, url_fetcher=fetcher)
        return doc.write_pdf(pdf_variant=None)
    except FatalURLFetchingError as exc:
        raise InputError(f"report asset refused: {exc}") from None


def render_html(context: dict) -> str:
    env = jinja_env()
    return env.get_template("report.html.j2").render(**context)
