"""Bad project files: exit 3, a message naming the key path, no traceback, nothing written."""
from __future__ import annotations

import pytest

from pjreport.cli import app
from tests.conftest import plain


def build(runner, path, tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(app, ["build", str(path), "-o", str(out), "-q"])
    return res, plain(res.stderr), out


def assert_nothing_written(out):
    assert not out.exists() or not any(out.iterdir())


def test_wrong_dimension_names_the_key_path(runner, tmp_path, variant):
    def bad(d):
        d["soil"]["layers"][0]["friction_angle"] = "38 m"

    res, err, out = build(runner, variant(bad), tmp_path)
    assert res.exit_code == 3
    assert "soil.layers[0].friction_angle" in err and "angle" in err
    assert "Traceback" not in res.output
    assert_nothing_written(out)


def test_misspelt_key_suggests_the_closest(runner, tmp_path, variant):
    def bad(d):
        d["soil"]["layers"][0]["frction_angle"] = d["soil"]["layers"][0].pop("friction_angle")

    res, err, _ = build(runner, variant(bad), tmp_path)
    assert res.exit_code == 3
    assert "soil.layers[0].frction_angle" in err and "did you mean 'friction_angle'" in err
    assert "soil.layers[0].friction_angle: required key is missing" in err


def test_misspelt_model_option_suggests_the_closest(runner, tmp_path, variant):
    def bad(d):
        d["models"]["face_pressure"][0] = {"id": "modified_protodyakonov", "arch_spam": "transverse"}

    res, err, _ = build(runner, variant(bad), tmp_path)
    assert res.exit_code == 3
    assert "models.face_pressure[0].arch_spam" in err and "did you mean 'arch_span'" in err


def test_unknown_model_id_lists_the_available_ones(runner, tmp_path, variant):
    def bad(d):
        d["models"]["normal_force"] = "no_such_backend"

    res, err, _ = build(runner, variant(bad), tmp_path)
    assert res.exit_code == 3
    assert "models.normal_force" in err and "terzaghi_arching" in err


@pytest.mark.parametrize("mutate, fragment", [
    (lambda d: d["pipe"].__setitem__("inner_diameter", -1), "pipe.inner_diameter"),
    (lambda d: d["soil"]["layers"][0].__setitem__("unit_weight", 19.5), "soil.layers[0].unit_weight"),
    (lambda d: d["machine"].__setitem__("type", "tbm"), "machine.type"),
    (lambda d: d["machine"].__setitem__("shield_diameter", "3 m"), "machine.shield_diameter"),
    (lambda d: d["lubrication"].__setitem__("sand_slurry_mass_ratio", "1:x"), "lubrication.sand_slurry_mass_ratio"),
    (lambda d: d["alignment"].__setitem__("gradients", [{"from": "0 m", "to": "900 m", "slope": "1 %"}]), "alignment.gradients[0].to"),
    (lambda d: d.pop("pipe"), "pipe: required key is missing"),
])
def test_invalid_values_name_their_key(runner, tmp_path, variant, mutate, fragment):
    res, err, out = build(runner, variant(mutate), tmp_path)
    assert res.exit_code == 3, res.output
    assert fragment in err
    assert_nothing_written(out)


def test_plain_number_in_si_with_implausible_value_hints_the_unit(runner, tmp_path, variant):
    res, err, _ = build(runner, variant(lambda d: d["soil"]["layers"][0].__setitem__("unit_weight", 19.5)), tmp_path)
    assert "19.5 kN/m^3" in err or "k N/m^3" in err or "'19.5 kN/m^3'" in err or "19.5 kN" in err


def test_toml_syntax_error(runner, tmp_path, variant):
    res, err, _ = build(runner, variant(text="[pipe\ninner_diameter = 1\n"), tmp_path)
    assert res.exit_code == 3 and "TOML syntax error" in err and "line 1" in err


def test_missing_file(runner, tmp_path):
    res, err, _ = build(runner, tmp_path / "nope.toml", tmp_path)
    assert res.exit_code == 3 and "not found" in err


def test_validate_reports_errors_with_exit_3(runner, variant):
    res = runner.invoke(app, ["validate", str(variant(lambda d: d["alignment"].__setitem__("drive_length", "-5 m")))])
    assert res.exit_code == 3 and "alignment" in plain(res.stderr)


def test_debug_reraises(runner, variant):
    res = runner.invoke(app, ["--debug", "validate", str(variant(lambda d: d.pop("pipe")))])
    assert res.exit_code != 0 and res.exception is not None
