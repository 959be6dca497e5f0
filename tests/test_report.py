"""Static report: valid PNGs and a report.md whose numbers are the series' figures."""

import re

import numpy as np
import pytest

from motionopt.dashboard import write_report
from motionopt.dashboard.examples import swing_motion
from motionopt.dashboard.series import compute_all, format_value
from motionopt.physics.numeric import reference_from_joint_motion

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def cases(mini_biped):
    t, q, qd, qdd = swing_motion(mini_biped, duration=2.0, samples=41, posture="crouch")
    on = reference_from_joint_motion(mini_biped, t, q, qd, qdd, support="left_foot",
                                     friction=True, c_r=100.0)
    off = reference_from_joint_motion(mini_biped, t, q, qd, qdd, support="left_foot",
                                      friction=False)
    return [("friction on", on), ("friction off", off)]


@pytest.fixture(scope="module")
def report(cases, mini_biped, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    files = write_report(cases, mini_biped, out, summaries={"friction off": {"status": "converged"}})
    return out, files


def _figures_table(md: str) -> dict[str, list[str]]:
    """figure label -> cells (one per case) of the '## Figures' table."""
    section = md.split("## Figures", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.strip().splitlines()[2:]:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        rows[cells[0].replace("\\|", "|")] = cells[2:]
    return rows


def test_files_are_valid_pngs(report):
    out, files = report
    assert files[0] == out / "report.md"
    pngs = files[1:]
    assert {p.name for p in pngs} >= {"joint_angles.png", "torques.png", "joint_power.png",
                                      "energy.png", "energy_split.png", "contacts.png",
                                      "limit_ratios.png", "support.png"}
    import matplotlib.image as mpimg

    for p in pngs:
        data = p.read_bytes()
        assert len(data) > 10_000 and data.startswith(PNG_SIGNATURE), p.name
        image = mpimg.imread(p)
        assert image.shape[0] > 300 and image.shape[1] > 400
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_markdown_lists_every_case_figure_and_plot(report, cases):
    out, files = report
    md = (out / "report.md").read_text()
    for label, _ in cases:
        assert label in md
    table = _figures_table(md)
    for key in ("duration", "Joule losses", "friction losses", "mechanical work", "total energy",
                "peak torque ratio", "worst limit ratio"):
        assert key in table and len(table[key]) == 2
    for p in files[1:]:
        assert f"]({p.name})" in md
    assert "converged" in md  # run summary


def test_markdown_numbers_equal_the_series(report, cases, mini_biped):
    out, _ = report
    table = _figures_table((out / "report.md").read_text())
    series = compute_all(cases, mini_biped)
    for i, s in enumerate(series):
        for fig in s.figures:
            cell = table[fig.label][i]
            assert cell.split(" (")[0] == format_value(fig.value), fig.key
    # And independently of the series module: the total energy of each case.
    act = mini_biped.actuators
    for i, (_, ref) in enumerate(cases):
        p = (act.R / act.K_em**2 * ref.tau**2 + ref.tau * ref.qd).sum(axis=1)
        total = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(ref.t)))
        assert float(table["total energy"][i]) == pytest.approx(total, rel=1e-5)  # 6 digits
        duration = float(table["duration"][i])
        assert duration == pytest.approx(ref.duration, rel=1e-6)


def test_report_without_contacts(rotor, tmp_path):
    t = np.linspace(0, 1, 21)
    q = np.sin(np.pi * t)[:, None]
    ref = reference_from_joint_motion(rotor, t, q, np.pi * np.cos(np.pi * t)[:, None],
                                      -np.pi**2 * q, friction=False)
    files = write_report([("rotor", ref)], rotor, tmp_path)
    names = {p.name for p in files}
    assert "joint_angles.png" in names and "contacts.png" not in names
