"""Interface-friction tables: sourced cells, interpolation by mass ratio, missing cells, user and plugin tables."""
from __future__ import annotations

import types
from pathlib import Path

import pytest
from pydantic import ValidationError

from pjreport import hookimpl
from pjreport.contracts import FrictionCell, FrictionQuery, FrictionValue, InterfaceState
from pjreport.errors import InputError
from pjreport_friction import material_soil_matrix as msm
from pjreport_friction import user_table as ut

ROOT = Path(__file__).resolve().parents[1]


def q(material="concrete", state=InterfaceState.SAND, soil="sand", w=1.0):
    return FrictionQuery(material, state, soil, w)


def test_matrix_cells_and_sources():
    m, o = msm.MODEL, msm.Options()
    assert m.coefficient(q(), o).mu == 0.35  # Stein sliding 0.3-0.4, mid-range
    assert m.coefficient(q(soil="clay"), o).mu == 0.25
    assert m.coefficient(q(state=InterfaceState.SLURRY, w=0.0), o).mu == 0.05  # Namli & Guler ~0.05
    assert m.coefficient(q(), msm.Options(unlubricated="static", band="high")).mu == 0.60
    assert m.coefficient(q(state=InterfaceState.SLURRY, w=0.0), msm.Options(band="high")).mu == 0.091  # Hindawi Table 1
    assert all(c.source and c.provisional for c in m.cells())


def test_matrix_mixture_interpolated_by_mass_ratio_by_hand():
    m, o = msm.MODEL, msm.Options()
    v = m.coefficient(q(state=InterfaceState.MIXTURE, w=0.75), o)
    assert v.mu == pytest.approx(0.20 + (0.35 - 0.20) * 0.5, rel=1e-12)
    assert [c.state for c in v.cells] == ["mixture", "sand"]
    v = m.coefficient(q(state=InterfaceState.MIXTURE, w=0.25), o)
    assert v.mu == pytest.approx(0.05 + (0.20 - 0.05) * 0.5, rel=1e-12)
    # limits: the mixture at w -> 1 is sand alone, at w -> 0 slurry alone
    assert m.coefficient(q(state=InterfaceState.MIXTURE, w=1.0), o).mu == pytest.approx(0.35)
    assert m.coefficient(q(state=InterfaceState.MIXTURE, w=0.0), o).mu == pytest.approx(0.05)


@pytest.mark.parametrize("material,soil", [("steel", "sand"), ("grp", "sand"), ("vitrified_clay", "clay"), ("concrete", "silt")])
def test_matrix_missing_cells_name_the_key_and_the_fix(material, soil):
    with pytest.raises(InputError) as exc:
        msm.MODEL.coefficient(q(material=material, soil=soil), msm.Options())
    assert "pipe.material" in exc.value.message and f"{material}/sand/{soil}" in exc.value.message
    assert "user_table" in exc.value.hint


def test_matrix_slurry_in_clay_has_no_source():
    with pytest.raises(InputError, match="concrete/slurry/clay"):
        msm.MODEL.coefficient(q(state=InterfaceState.SLURRY, soil="clay", w=0.0), msm.Options())


def test_user_table_cells_wildcard_and_validation():
    cells = [
        {"material": "steel", "state": "sand", "mu_low": 0.3, "mu_base": 0.4, "mu_high": 0.5, "source": "site test A"},
        {"material": "steel", "state": "mixture", "mu_low": 0.1, "mu_base": 0.2, "mu_high": 0.3, "source": "site test B"},
        {"material": "steel", "state": "slurry", "mu_low": 0.05, "mu_base": 0.08, "mu_high": 0.1, "source": "site test C"},
        {"material": "steel", "state": "sand", "soil_class": "clay", "mu_low": 0.2, "mu_base": 0.25, "mu_high": 0.3, "source": "D"},
    ]
    o = ut.Options(cells=cells)
    assert ut.MODEL.coefficient(q(material="steel"), o).mu == 0.4  # wildcard cell
    assert ut.MODEL.coefficient(q(material="steel", soil="clay"), o).mu == 0.25  # exact cell wins
    v = ut.MODEL.coefficient(q(material="steel", state=InterfaceState.MIXTURE, w=0.5), o)
    assert v.cells[0].source == "user table: site test B"
    with pytest.raises(ValidationError, match="defined twice"):
        ut.Options(cells=[cells[0], cells[0]])
    with pytest.raises(ValidationError, match="mu_low <= mu_base <= mu_high"):
        ut.Options(cells=[dict(cells[0], mu_low=0.6)])
    with pytest.raises(ValidationError):
        ut.Options(cells=[{k: v for k, v in cells[0].items() if k != "source"}])


def _project_with(tmp_path, models_toml: str) -> Path:
    text = (ROOT / "projects" / "wuai-slurry.toml").read_text()
    start = text.index("[models]")
    end = text.index("[report]")
    p = tmp_path / "p.toml"
    p.write_text(text[:start] + "[models]\n" + models_toml + "\n\n" + text[end:])
    return p


def test_user_table_from_the_project_file_reaches_the_envelopes(tmp_path):
    from pjreport.build import compute
    from pjreport.plugins import load_registry

    p = _project_with(tmp_path, '''friction_table = { id = "user_table", cells = [
  { material = "concrete", state = "sand", mu_low = 0.3, mu_base = 0.3, mu_high = 0.3, source = "user sand" },
  { material = "concrete", state = "mixture", mu_low = 0.2, mu_base = 0.2, mu_high = 0.2, source = "user mix" },
  { material = "concrete", state = "slurry", mu_low = 0.1, mu_base = 0.1, mu_high = 0.1, source = "user slurry" },
] }''')
    _, _, results = compute(p, load_registry(), use_cache=False)
    assert results["envelopes"]["upper"]["mu"][0] == 0.3
    assert results["envelopes"]["best"]["friction_cells"][0]["source"] == "user table: user mix"


def test_a_plugin_can_provide_a_friction_table(tmp_path):
    from pjreport.build import compute
    from pjreport.plugins import load_registry

    class Flat:
        id, version, title, provenance, provisional = "flat_test_table", "0", "Flat", "test", False
        Options = msm.Options

        def cells(self):
            return (FrictionCell("*", "*", "*", 0.15, 0.15, 0.15, "test plugin", False),)

        def coefficient(self, query, options):
            return FrictionValue(0.15, list(self.cells()), "cell", False)

    mod = types.ModuleType("flat_table_plugin")
    mod.pjreport_friction_table_models = hookimpl(lambda: [Flat()])
    registry = load_registry(extra_plugins=[("flat_table_plugin", mod)])
    p = _project_with(tmp_path, 'friction_table = "flat_test_table"')
    _, _, results = compute(p, registry, use_cache=False)
    assert set(results["envelopes"]["lower"]["mu"]) == {0.15}
    assert results["envelopes"]["best"]["friction_cells"][0]["source"] == "test plugin"
