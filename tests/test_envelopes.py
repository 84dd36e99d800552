"""Envelope invariants: upper >= best >= lower at every station; forces grow along the drive."""
from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from pjreport.cli import app
from tests.conftest import PROJECTS


def results_of(runner, path, out):
    res = runner.invoke(app, ["build", str(path), "-o", str(out), "--format", "json", "-q"])
    assert res.exit_code == 0, res.output
    return json.loads((out / "results.json").read_text())


def assert_ordered(r):
    up, best, low = (np.array(r["envelopes"][k]["force_kN"]) for k in ("upper", "best", "lower"))
    assert np.all(up >= best) and np.all(best >= low)
    for k in ("upper", "best", "lower"):
        f = np.array(r["envelopes"][k]["friction_kN"])
        assert f[0] == 0 and np.all(np.diff(f) >= 0)  # friction accumulates along the string
    assert not r["warnings"]


@pytest.mark.parametrize("name", ["wuai-slurry", "wuai-epb", "wuai-hand-shield"])
def test_examples_are_ordered(runner, tmp_path, name):
    assert_ordered(results_of(runner, PROJECTS / f"{name}.toml", tmp_path))


@pytest.mark.parametrize("phi, cover, ratio", list(itertools.product(["30 deg", "42 deg"], ["4 m", "25 m"], ["1:3", "3:1"])))
def test_variants_are_ordered(runner, tmp_path, variant, phi, cover, ratio):
    def mutate(d):
        d["soil"]["layers"][0]["friction_angle"] = phi
        d["alignment"]["stations"] = [{"chainage": "0 m", "cover": cover}]
        d["soil"]["layers"][0]["bottom"] = "60 m"
        d["lubrication"]["sand_slurry_mass_ratio"] = ratio

    r = results_of(runner, variant(mutate), tmp_path)
    assert_ordered(r)


def test_mass_ratio_moves_the_best_envelope_between_the_bounds(runner, tmp_path, variant):
    forces = []
    for i, ratio in enumerate(["0:1", "1:3", "1:1", "3:1", "1:0"]):
        r = results_of(runner, variant(lambda d: d["lubrication"].__setitem__("sand_slurry_mass_ratio", ratio),
                                       name=f"r{i}.toml"), tmp_path / f"o{i}")
        forces.append(r["envelopes"]["best"]["friction_kN_per_m"][-1])
        if ratio == "1:0":
            assert forces[-1] == pytest.approx(r["envelopes"]["upper"]["friction_kN_per_m"][-1])
    assert forces == sorted(forces)
