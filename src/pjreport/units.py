"""Units at the edges: parse user quantities with pint, hand plain SI floats inward.

Every quantity in a project file may be written as

* a plain number, read in the documented SI unit of the key (angles: degrees,
  the one exception, because nobody writes a friction angle in radians),
* a string with units, ``"3.5 m"``, ``"19.5 kN/m^3"``, ``"38 deg"``, ``"-1.42 %"``,
* a table ``{ value = 450, unit = "kPa" }``.

The string forms are checked for dimension. Inside pjreport every value is a
float in SI (m, N, Pa, N/m^3, rad); the report converts back for display.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Annotated, Any

from pydantic import BeforeValidator, WithJsonSchema


@lru_cache(maxsize=1)
def registry():
    """The package's one pint registry, created on first use (0.5-1 s)."""
    import pint

    try:  # the parsed-definitions cache halves start-up; fall back where the cache folder is not writable
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=":auto:")
    except OSError:
        return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


@dataclass(frozen=True)
class Dimension:
    """A physical dimension as pjreport stores it."""

    name: str  # human name, used in messages
    pint_dim: str  # pint dimensionality string, e.g. "[length]"
    si_unit: str  # unit stored internally (plain SI floats)
    plain_unit: str  # unit of a plain number in the project file
    display: str  # unit shown in messages/schema


# Display conversion: SI value x scale -> shown in unit.
DISPLAY = {
    "length": (1.0, "m"), "force": (1e-3, "kN"), "pressure": (1e-3, "kPa"), "unit weight": (1e-3, "kN/m³"),
    "force per length": (1e-3, "kN/m"), "angle": (180.0 / math.pi, "deg"), "ratio": (1.0, "-"),
    "volume": (1.0, "m³"), "density": (1.0, "kg/m³"),
}

LENGTH = Dimension("length", "[length]", "m", "m", "m")
FORCE = Dimension("force", "[force]", "N", "N", "N")
PRESSURE = Dimension("pressure", "[pressure]", "Pa", "Pa", "Pa")
UNIT_WEIGHT = Dimension("unit weight", "[force] / [length] ** 3", "N/m^3", "N/m^3", "N/m^3")
FORCE_PER_LENGTH = Dimension("force per length", "[force] / [length]", "N/m", "N/m", "N/m")
ANGLE = Dimension("angle", "", "rad", "deg", "deg")
RATIO = Dimension("ratio", "", "", "", "-")  # slopes, "1.42 %" -> 0.0142
VOLUME = Dimension("volume", "[length] ** 3", "m^3", "m^3", "m^3")
DENSITY = Dimension("density", "[mass] / [length] ** 3", "kg/m^3", "kg/m^3", "kg/m^3")


def _normalise_text(text: str) -> str:
    # pint does not read a bare "%" and users write "kN/m3" as often as "kN/m^3".
    text = text.strip().replace("%", " percent ")
    for sym in ("m3", "m2"):
        text = text.replace(f"/{sym}", f"/{sym[0]}^{sym[1]}")
    return text


def to_si(value: Any, dim: Dimension) -> float:
    """Convert a user value to a float in ``dim.si_unit``.

    Raises ``ValueError`` with a message that names the expected dimension; pydantic
    prefixes it with the key path.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a {dim.name}, got a boolean")
    if isinstance(value, dict):
        if set(value) != {"value", "unit"}:
            raise ValueError("a quantity table needs exactly the keys 'value' and 'unit'")
        value = f"{value['value']} {value['unit']}"
    if isinstance(value, (int, float)):
        x = float(value)
        if not math.isfinite(x):
            raise ValueError(f"{value!r} is not a finite number")
        if dim is ANGLE:
            return math.radians(x)
        return x
    if not isinstance(value, str):
        raise ValueError(f"expected a number or a string with units for a {dim.name}, got {type(value).__name__}")
    import pint

    ureg = registry()
    try:
        q = ureg.Quantity(_normalise_text(value))
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AttributeError, ValueError, TypeError) as exc:
        raise ValueError(f"cannot read {value!r} as a {dim.name} ({exc})") from None
    if not isinstance(q, ureg.Quantity):  # a bare number in a string
        q = ureg.Quantity(float(q), dim.plain_unit or "dimensionless")
    target = dim.si_unit or "dimensionless"
    if dim is ANGLE and q.dimensionless and q.units == ureg.dimensionless:
        q = ureg.Quantity(q.magnitude, "deg")
    try:
        x = float(q.m_as(target))
    except pint.errors.DimensionalityError:
        raise ValueError(
            f"{value!r} has units of {q.dimensionality}, expected a {dim.name} (e.g. '{dim.display}')"
        ) from None
    if not math.isfinite(x):
        raise ValueError(f"{value!r} is not finite")
    return x


def quantity(dim: Dimension, description: str = ""):
    """Annotated float type for a pydantic field holding ``dim`` in SI."""

    def _parse(v: Any) -> float:
        return to_si(v, dim)

    schema = {
        "anyOf": [
            {"type": "number", "description": f"in {dim.plain_unit or 'ratio'}"},
            {"type": "string", "description": f"{dim.name} with units, e.g. '1 {dim.display}'"},
            {
                "type": "object",
                "properties": {"value": {"type": "number"}, "unit": {"type": "string"}},
                "required": ["value", "unit"],
            },
        ],
        "x-pjreport-dimension": dim.name,
        "x-pjreport-unit": dim.plain_unit,
    }
    if description:
        schema["description"] = description
    return Annotated[float, BeforeValidator(_parse), WithJsonSchema(schema), dim]


Length = quantity(LENGTH)
Force = quantity(FORCE)
Pressure = quantity(PRESSURE)
UnitWeight = quantity(UNIT_WEIGHT)
ForcePerLength = quantity(FORCE_PER_LENGTH)
Angle = quantity(ANGLE)
Ratio = quantity(RATIO)
Volume = quantity(VOLUME)
Density = quantity(DENSITY)
