"""``pjreport diagnose`` and ``pjreport build --measured`` end to end (exit codes, outputs, report)."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import synthlog as S

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ROOT / "projects" / "wuai-slurry.toml"


def pjreport(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "pjreport.cli", *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def small_log(tmp_path_factory):
    """A quick log (one reading per 2 m) with a face offset: the CLI path, not the statistics."""
    _, outcome = S.prediction(PROJECT)
    cols = S.make_log(outcome, seed=7, effects={"face_offset": {"offset_N": 2e6}}, spacing_m=2.0, sigma_N=300e3)
    return S.write_csv(cols, tmp_path_factory.mktemp("log") / "small.csv", ["SYNTHETIC log for the CLI test"])


def test_diagnose_writes_the_block_and_finds_the_offset(tmp_path, small_log):
    out = tmp_path / "diag.json"
    r = pjreport("diagnose", PROJECT, "--measured", small_log, "--json", out, "-q")
    assert r.returncode == 0, r.stderr
    block = json.loads(out.read_text())
    assert [s["effect"] for s in block["selected"]] == ["face_offset"]
    assert abs(block["selected"][0]["params"]["offset_kN"] - 2000) < 300
    assert block["log"]["synthetic"] is True
    assert "face_offset" in r.stdout and "ACCEPTED" in r.stdout


def test_diagnose_outdir_has_report_section_with_synthetic_banner(tmp_path, small_log):
    r = pjreport("diagnose", PROJECT, "--measured", small_log, "-o", tmp_path / "out", "-q")
    assert r.returncode == 0, r.stderr
    html = (tmp_path / "out" / "report.html").read_text()
    assert "SYNTHETIC DATA" in html and "Selected effects" in html and "face_offset" in html
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert results["diagnosis"] == json.loads((tmp_path / "out" / "diagnosis.json").read_text())


def test_build_with_measured_fills_results_diagnosis(tmp_path, small_log):
    r = pjreport("build", PROJECT, "--measured", small_log, "-o", tmp_path, "--format", "json,html", "-q")
    assert r.returncode == 0, r.stderr
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["diagnosis"]["baseline"] == "best" and results["diagnosis"]["n_points"] == 415


def test_build_without_measured_keeps_diagnosis_null_and_shows_the_band(tmp_path):
    r = pjreport("build", PROJECT, "-o", tmp_path, "--format", "json,html", "-q")
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "results.json").read_text())["diagnosis"] is None
    html = (tmp_path / "report.html").read_text()
    assert "24.6-50.0 kN/m" in html
    # best envelope 72.6 kN/m: above the published band
    assert "best (mixture)</td><td>72.6</td>" in html.replace("\n", "")


def test_invalid_log_exit_3_names_row_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("distance_m,force_kN\n" + "".join(f"{i},{100 + i}\n" for i in range(30)) + "31,-5\n")
    out = tmp_path / "out"
    r = pjreport("diagnose", PROJECT, "--measured", bad, "-o", out, "--json", tmp_path / "d.json")
    assert r.returncode == 3
    assert "line 32, column 'force_kN': negative force" in r.stderr
    assert not out.exists() and not (tmp_path / "d.json").exists()
    r = pjreport("build", PROJECT, "--measured", bad, "-o", out)
    assert r.returncode == 3 and not out.exists()


def test_diagnose_without_measured_data_is_a_usage_error():
    r = pjreport("diagnose", PROJECT)
    assert r.returncode == 2 and "no measured data" in r.stderr


def test_measured_section_in_project_file(tmp_path, small_log):
    text = PROJECT.read_text().replace('friction_band = "validation/', f'friction_band = "{ROOT}/projects/validation/')
    text += f'\n[measured]\nfile = "{small_log.name}"\nbootstrap = 0\neffects = ["face_offset", "friction_change"]\n'
    proj = tmp_path / "p.toml"
    proj.write_text(text)
    shutil.copy(small_log, tmp_path / small_log.name)
    r = pjreport("diagnose", proj, "--json", "-", "-q")
    assert r.returncode == 0, r.stderr
    block = json.loads(r.stdout)
    assert {c["effect"] for c in block["candidates"]} == {"face_offset", "friction_change"}
    assert block["selected"][0]["params_ci"]["offset_kN"] is None  # bootstrap = 0
    proj.write_text(text.replace('"friction_change"]', '"no_such_effect"]'))
    r = pjreport("validate", proj)
    assert r.returncode == 3 and "measured.effects" in r.stderr
