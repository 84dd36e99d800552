"""report.html in a real browser (issue 5): headless Chromium loads the file, takes a
screenshot (desktop and phone width), and the page rendered: not blank, the summary
table in the DOM, nothing on the console. `.ci/run` installs Debian's chromium."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pjreport.cli import app

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "projects" / "wuai-slurry.toml"
CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (Debian: apt-get install chromium)")


def chromium(url: str, *args: str, tmp: Path) -> subprocess.CompletedProcess:
    """One headless run; console messages go to stderr as 'CONSOLE' log lines."""
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
           "--no-first-run", "--no-default-browser-check", f"--user-data-dir={tmp / 'profile'}",
           "--enable-logging=stderr", "--v=0", "--virtual-time-budget=3000", *args, url]
    env = dict(os.environ, HOME=str(tmp))
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env)


def console_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


def not_blank(png: Path) -> None:
    from PIL import Image, ImageStat

    img = Image.open(png).convert("L")
    assert img.width > 300 and img.height > 300
    assert ImageStat.Stat(img).stddev[0] > 10, "screenshot is blank"
    assert sum(img.histogram()[:128]) / (img.width * img.height) > 0.01, "no dark text in the screenshot"


@pytest.fixture(scope="module")
def report_html(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("browser")
    for sub in EXAMPLE.parent.iterdir():  # the data folders the example refers to
        if sub.is_dir() and sub.name != "build":
            shutil.copytree(sub, d / sub.name, dirs_exist_ok=True)
    project = d / EXAMPLE.name
    shutil.copy(EXAMPLE, project)
    result = CliRunner().invoke(app, ["build", str(project), "-o", str(d / "out"), "--format", "html", "-q"])
    assert result.exit_code in (0, 1), result.output
    return d / "out" / "report.html"


@pytest.mark.parametrize("size", ["1280,1600", "390,844"], ids=["desktop", "phone"])
def test_report_renders_in_chromium(report_html, tmp_path, size):
    shot = tmp_path / "shot.png"
    run = chromium(report_html.as_uri(), f"--window-size={size}", f"--screenshot={shot}", tmp=tmp_path)
    assert shot.exists(), run.stderr[-2000:]
    not_blank(shot)
    assert console_lines(run.stderr) == []


def test_summary_table_is_in_the_rendered_dom(report_html, tmp_path):
    run = chromium(report_html.as_uri(), "--dump-dom", tmp=tmp_path)
    assert 'id="summary-table"' in run.stdout
    assert "Maximum jacking force" in run.stdout
    assert console_lines(run.stderr) == []


def test_console_errors_are_detected(tmp_path):
    """The check above is not vacuous: a page that logs an error is caught."""
    page = tmp_path / "bad.html"
    page.write_text("<!DOCTYPE html><p>x</p><script>console.error('boom')</script>")
    run = chromium(page.as_uri(), "--dump-dom", tmp=tmp_path)
    assert any("boom" in line for line in console_lines(run.stderr))


def test_phone_width_has_no_horizontal_page_scroll(report_html, tmp_path):
    """Readable on a phone: wide tables scroll inside themselves, the page does not.
    A probe copy of the page (the report itself has no script) reports the widths."""
    probe = tmp_path / "probe.html"
    script = ("<script>addEventListener('load', () => { const d = document.documentElement;"
              " document.body.setAttribute('data-widths', d.scrollWidth + ' ' + d.clientWidth); });</script></body>")
    probe.write_text(report_html.read_text().replace("</body>", script))
    run = chromium(probe.as_uri(), "--window-size=390,844", "--dump-dom", tmp=tmp_path)
    scroll, client = map(int, re.search(r'data-widths="(\d+) (\d+)"', run.stdout).groups())
    assert scroll <= client, f"page is {scroll} px wide in a {client} px viewport"
