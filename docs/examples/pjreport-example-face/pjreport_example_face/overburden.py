"""Face pressure = K x total effective overburden at the axis + water (a deliberately simple example).

    p = K sigma'_v,axis + u_axis,    F = p pi D_s^2 / 4

Source: none (illustration of the plugin API). Validity: none claimed.
"""
from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field

from pjreport import hookimpl
from pjreport.contracts import FaceResult, Trace


class Options(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    K: float = Field(1.0, gt=0, le=2, description="ratio of face pressure to effective overburden")


class OverburdenFace:
    id = "example_overburden"
    version = "0.1.0"
    title = "Example: K x overburden + water"
    provenance = "illustration of the plugin API (docs/examples)"
    provisional = True
    Options = Options

    def face_pressure(self, section, options, ctx):
        g = section.ground
        t = Trace("Face pressure: example overburden", section.chainage_m)
        sv = g.effective_vertical_stress(section.axis_depth_m)
        u = g.pore_pressure(section.axis_depth_m)
        p = t.add("Face pressure", "p", "K sigma'_v + u", f"{options.K} x {sv / 1e3:.1f} + {u / 1e3:.1f} kPa",
                  (options.K * sv + u) / 1e3, "kPa") * 1e3
        F = p * math.pi * section.shield_diameter_m**2 / 4
        return FaceResult(pressure_Pa=p, force_N=F, earth_Pa=options.K * sv, water_Pa=u, trace=t)


@hookimpl
def pjreport_face_pressure_models():
    return [OverburdenFace()]
