"""The dashboard really shows in a browser: a `.rrd` written by `write_dashboard` (what
`motionopt dashboard --save` writes), served by `rerun --serve-web FILE.rrd` and opened in headless
chromium (Debian's package, WebGL 2 by SwiftShader), driven by puppeteer-core from npm. Served from
a file the viewer opened on `log_time` with every series panel empty until the blueprint selected
the motion's timeline. (`motionopt dashboard --web` streams the same recording and blueprint live:
tests/test_dashboard.py and test_dashboard_cli.py check its server, page and URL.)

The first view must show both robots in 3D (one with a simulated motion drawn over it), data in
every time-series panel of the overview (both cases' colours where friction separates them) and
the study text: a screenshot's pixels are measured in those regions (coloured pixels for the robots and
the curves, dark pixels for the text), once by the page while it waits for the viewer and again
here from the saved PNG. Skipped with a reason where chromium, node or the npm packages are
missing (`.ci/run` installs them: `apt-get install chromium`, `npm ci` in tests/browser).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motionopt.dashboard import write_dashboard
from motionopt.dashboard.examples import friction_comparison, perturbed_motion
from motionopt.dashboard.rerun_dashboard import grpc_url, rerun_cli, stop_server, web_viewer_url
from motionopt.dashboard.series import case_color

BROWSER_DIR = Path(__file__).parent / "browser"
SCRIPT = BROWSER_DIR / "screenshot.mjs"
WIDTH, HEIGHT = 1000, 625  # SwiftShader's cost grows with the pixels: 1600 x 1000 takes 1.7x the CPU
# The viewer (wasm + SwiftShader, ~24 CPU-seconds of chromium at this size) showed the whole first
# view after 39-76 s on the 2-core machine at load 9-16 (docs/dashboards.md), and had not yet after
# 160 s at load 5-6 beside two Talos solves (issue 22's loaded run: the data still arriving, the
# panels empty); the page is polled, so a quieter machine does not wait for the limit.
TIMEOUT_S = 600

# Where the first view puts things (fractions of the page), from the blueprint: the 3D views and
# the study text share the left 2/5 (rows 3:2), the overview grid of 2 x 3 panels the right 3/5.
# Each box lies well inside its panel, below its title bar. Case colours come from series.case_color.
REGIONS = [
    {"name": "3D friction on", "x0": 0.01, "x1": 0.19, "y0": 0.09, "y1": 0.58, "metric": "chroma", "min": 0.004},
    {"name": "3D friction off", "x0": 0.21, "x1": 0.39, "y0": 0.09, "y1": 0.58, "metric": "chroma", "min": 0.004},
    {"name": "study text", "x0": 0.005, "x1": 0.39, "y0": 0.66, "y1": 0.95, "metric": "dark", "min": 0.01},
    # friction changes energy and torques: both cases' curves must be there (blue and orange)
    *[{"name": f"{panel}, {case}", "x0": x0, "x1": x0 + 0.27, "y0": 0.14, "y1": 0.36, "metric": "color",
       "rgb": list(case_color(i)), "min": 0.003}
      for panel, x0 in (("total energy", 0.42), ("torque-speed ratio", 0.72))
      for i, case in enumerate(("friction on", "friction off"))],
    {"name": "position ratio", "x0": 0.42, "x1": 0.69, "y0": 0.43, "y1": 0.65, "metric": "chroma", "min": 0.003},
    {"name": "cone margin", "x0": 0.72, "x1": 0.99, "y0": 0.43, "y1": 0.65, "metric": "chroma", "min": 0.003},
    {"name": "ZMP margin", "x0": 0.42, "x1": 0.69, "y0": 0.72, "y1": 0.93, "metric": "chroma", "min": 0.003},
]


def _browser() -> str | None:
    for candidate in (os.environ.get("MOTIONOPT_CHROMIUM"), shutil.which("chromium"), "/usr/bin/chromium"):
        if candidate and Path(candidate).is_file():
            return candidate
    return None


def _missing() -> str | None:
    if _browser() is None:
        return "no chromium installed (apt-get install chromium; .ci/run does)"
    if shutil.which("node") is None:
        return "no node installed"
    if not (BROWSER_DIR / "node_modules" / "puppeteer-core").is_dir():
        return "puppeteer-core not installed (cd tests/browser && npm ci; .ci/run does)"
    return None


pytestmark = pytest.mark.skipif(_missing() is not None, reason=_missing() or "")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def region_fractions(png: Path) -> dict[str, float]:
    """The regions' fractions measured from the saved PNG (matplotlib's decoder, not the page's)."""
    import matplotlib.image as mpimg

    image = mpimg.imread(png)[..., :3] * 255.0
    h, w, _ = image.shape
    out = {}
    for r in REGIONS:
        box = image[int(r["y0"] * h):int(r["y1"] * h), int(r["x0"] * w):int(r["x1"] * w)]
        hi, lo = box.max(axis=-1), box.min(axis=-1)
        if r["metric"] == "color":
            out[r["name"]] = float(np.mean(np.max(np.abs(box - np.array(r["rgb"])), axis=-1) < 40))
        else:
            out[r["name"]] = float(np.mean(hi < 90) if r["metric"] == "dark" else np.mean(hi - lo > 30))
    return out


def _serve_file(rrd: Path, grpc_port: int, web_port: int):
    """`rerun --serve-web FILE.rrd` on localhost (how the issue saw the empty panels): (process, URL)."""
    proc = subprocess.Popen([rerun_cli(), "--serve-web", str(rrd), "--bind", "127.0.0.1", "--port", str(grpc_port),
                             "--web-viewer-port", str(web_port)], stdin=subprocess.DEVNULL,
                            env={**os.environ, "RUST_LOG": "warn"})
    deadline = time.monotonic() + 300  # s: a loaded machine
    for port in (grpc_port, web_port):
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            assert proc.poll() is None and time.monotonic() < deadline, "the rerun server did not start"
            time.sleep(0.1)
    return proc, web_viewer_url("127.0.0.1", web_port, grpc_url(f"127.0.0.1:{grpc_port}"))


@pytest.fixture(scope="module")
def first_view(mini_biped, tmp_path_factory):
    """(screenshot, the page's report) of the web viewer on a small friction comparison's .rrd."""
    out = tmp_path_factory.mktemp("browser")
    cases = friction_comparison(mini_biped, support="left_foot", samples=21)
    # a simulated motion over "friction on" (a stand-in until the simulate stage writes one)
    cases[0] = replace(cases[0], simulated=perturbed_motion(cases[0].reference, lag=0.1, tilt=0.3))
    rrd = write_dashboard(cases, mini_biped, out / "comparison.rrd")
    proc, url = _serve_file(rrd, _free_port(), _free_port())
    try:
        (out / "regions.json").write_text(json.dumps(REGIONS))
        shot = out / "first_view.png"
        run = subprocess.run(["node", str(SCRIPT), "--url", url, "--out", str(shot), "--browser", _browser(),
                              "--regions", str(out / "regions.json"), "--width", str(WIDTH),
                              "--height", str(HEIGHT), "--timeout-ms", str(TIMEOUT_S * 1000)],
                             capture_output=True, text=True, timeout=TIMEOUT_S + 60, cwd=BROWSER_DIR)
    finally:
        stop_server(proc)
    lines = run.stdout.strip().splitlines()
    assert lines, f"no report from the browser script (exit {run.returncode}): {run.stderr[-2000:]}"
    report = json.loads(lines[-1])
    assert report["ok"], report
    print(f"first view: {shot} after {report['seconds']:.1f} s (canvas {report['canvas_seconds']:.1f} s; "
          f"ready at {report['ready_at']})")
    return shot, report


def test_the_viewer_starts_with_webgl2(first_view):
    _shot, report = first_view
    assert report["webgl2"], report["console"]
    assert not [line for line in report["console"] if line.startswith("pageerror")], report["console"]


def test_the_first_view_shows_robots_series_and_text(first_view):
    shot, report = first_view
    assert report["ready"], f"regions never all drew content: {report['regions']} (see {shot})"
    fractions = region_fractions(shot)
    for r in REGIONS:
        assert fractions[r["name"]] >= r["min"], (r["name"], fractions, str(shot))


def test_the_screenshot_is_not_blank(first_view):
    import matplotlib.image as mpimg

    shot, _report = first_view
    image = mpimg.imread(shot)[..., :3]
    assert image.shape[:2] == (HEIGHT, WIDTH)
    assert image.std() > 0.05  # a blank or single-colour page has ~0
    assert len(np.unique((image * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 500
