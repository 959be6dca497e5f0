"""Controller-rate grids (issue 11, item 6): the reference, the tables and the FMU have rows at
t_k = k / rate exactly, and the motion's end T as a last row when T is not on that grid (never
rows stretched to end at T, never the end dropped); sidecars and the FMU say so. A rotor
rest-to-rest motion made by hand (no solve), T = 0.4987 s at 200 Hz (99.74 periods).
"""

from __future__ import annotations

import json

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description

from motionopt.export import export_reference
from motionopt.export.resample import resample
from motionopt.export.tables import read_csv, sample_rate
from motionopt.physics.sampling import sample_reference
from motionopt.problem.build import build_problem
from motionopt.motion.reference import controller_times

from dense_cases import hand_made_solution
from optim_cases import rotor_config

RATE = 200.0
T = 0.4987  # 99.74 periods: the grid ends at 0.495 s, then the end row at 0.4987 s


def _rotor(T_end):
    problem = build_problem(rotor_config(D=1.0, T=T_end, n_coef=9, n_int=21))
    C = np.array([0.0, 0.0, 0.0, 0.2, 0.5, 0.8, 1.0, 1.0, 1.0])[:, None]  # rest to rest over 1 rad
    sol = hand_made_solution(problem, C, T_end)
    return problem, sol, sample_reference(problem, sol, RATE, {"study": "rotor_grid"})


@pytest.fixture(scope="module")
def rotor_motion():
    return _rotor(T)


def test_controller_times_are_k_over_rate_and_end_at_T():
    t, at = controller_times(0.0, T, RATE)
    k = np.arange(len(t) - 1)
    assert len(t) == 101  # 0 .. 99 / 200 s, then T
    assert np.max(np.abs(t[:-1] - k / RATE)) <= 1e-12
    assert t[-1] == T and T - t[-2] == pytest.approx(0.0037, abs=1e-12) and np.array_equal(at, t)
    # an end on the grid is that grid row, not a grid row plus a duplicate
    t, at = controller_times(0.0, 0.5, RATE)
    assert np.array_equal(t, np.arange(101) / RATE) and at[-1] == 0.5
    # an optimizer's final time a few ns off a grid time (the kick's, 8.7 ns short of 80 periods;
    # 3.3 ns past 60 periods): that grid row is the last one and carries the end
    for t_end, rows in ((0.39999999133358777, 81), (0.3000000033032677, 61)):
        t, at = controller_times(0.0, t_end, RATE)
        assert len(t) == rows and np.max(np.abs(t - np.arange(rows) / RATE)) <= 1e-12
        assert at[-1] == t_end and np.array_equal(at[:-1], t[:-1])
    # 1e-3 of a period away is off the grid: its own last row
    t, _ = controller_times(0.0, 0.3 + 1.01e-3 / RATE, RATE)
    assert len(t) == 62 and t[-2] == 60 / RATE
    # a start off zero: t0 + k / rate
    t, _ = controller_times(0.5, 1.05, 10.0)
    assert np.allclose(t, np.r_[0.5 + np.arange(6) / 10, 1.05], rtol=0, atol=1e-15)


def test_sample_reference_rows_at_k_over_rate_and_the_end_row(rotor_motion):
    problem, sol, ref = rotor_motion
    t = ref.t
    k = np.arange(len(t) - 1)
    assert np.max(np.abs(t[:-1] - k / RATE)) <= 1e-12
    assert t[-1] == sol.T
    # every row is the motion at its own time (the splines there), the end row the state at T
    q, qd, qdd = sol.joints(t)
    assert np.array_equal(ref.q, q) and np.array_equal(ref.qd, qd) and np.array_equal(ref.qdd, qdd)
    assert ref.q[-1, 0] == pytest.approx(1.0, abs=1e-12) and abs(ref.qd[-1, 0]) < 1e-12
    grid = ref.meta["grid"]
    assert grid["rate_hz"] == RATE and grid["rows_on_grid"] == 100 and grid["t_end"] == T
    assert grid["end"] == "last row at the motion's end, off the grid" and grid["end_shift"] == 0.0
    assert grid["last_interval"] == pytest.approx(0.0037, abs=1e-12)
    assert sample_rate(ref.t, ref.meta) == RATE
    assert sample_rate(ref.t) == pytest.approx(RATE, rel=1e-12)  # from the times alone, too


def test_an_end_a_few_ns_off_the_grid_is_the_last_grid_row():
    """T = 0.3 s + 3.3 ns (a final time at its bound, within IPOPT's tolerance): 61 rows at
    k / 200, the last one the state at T (not a second row 3.3 ns later)."""
    T_end = 0.3000000033032677
    _, sol, ref = _rotor(T_end)
    assert len(ref.t) == 61 and np.max(np.abs(ref.t - np.arange(61) / RATE)) <= 1e-12
    q, qd, qdd = sol.joints(np.r_[ref.t[:-1], T_end])
    assert np.array_equal(ref.q, q) and np.array_equal(ref.qdd, qdd)
    grid = ref.meta["grid"]
    assert grid["rows_on_grid"] == 61 and grid["end"] == "last grid row carries the motion's end"
    assert grid["end_shift"] == pytest.approx(-3.3032677e-9, rel=1e-6)


def test_sidecars_say_how_the_rows_were_made(rotor_motion, tmp_path):
    _, _, ref = rotor_motion
    export_reference(ref, tmp_path, ["csv", "openhrp"], name="rotor")
    for side in ("rotor.csv.json", "rotor.openhrp.json"):
        grid = json.loads((tmp_path / side).read_text())["grid"]
        assert grid["rate_hz"] == RATE and grid["rows_on_grid"] == 100
        assert grid["rule"] == "t_k = t_0 + k / rate_hz" and grid["t_end"] == T
        assert "last row at the motion's end t = 0.4987 s, 3.7 ms after the previous one" in grid["text"]
    back = read_csv(tmp_path / "rotor.csv")
    assert np.array_equal(back.t, ref.t)  # the CSV's time column is the reference's, bit for bit
    pos = np.loadtxt(tmp_path / "rotor.pos")
    assert np.array_equal(pos[:, 0], ref.t)


def test_resampling_keeps_k_over_rate_and_the_end(rotor_motion):
    _, sol, ref = rotor_motion
    down = resample(ref, 30.0)  # 14.96 periods of 1/30 s
    k = np.arange(len(down.t) - 1)
    assert len(down.t) == 16 and np.max(np.abs(down.t[:-1] - k / 30.0)) <= 1e-12
    assert down.t[-1] == T and down.q[-1, 0] == ref.q[-1, 0]
    assert down.meta["grid"]["rate_hz"] == 30.0 and down.meta["grid"]["rows_on_grid"] == 15


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_at_the_controller_rate_plays_the_rows(rotor_motion, private_cache_dir, tmp_path, version):
    """fmpy steps the FMU at 1 / rate: at k / rate its outputs are the table rows; one period after
    the last grid row (past T, the FMU holds) the end row, as a player of one row per period does."""
    _, _, ref = rotor_motion
    (path,) = export_reference(ref, tmp_path, [f"fmu{version}"], name="rotor")
    md = read_model_description(str(path))
    assert float(md.defaultExperiment.stepSize) == 1.0 / RATE
    assert "rows at t = t_0 + k / 200 Hz exactly (k = 0..99)" in md.description
    assert "last row at the motion's end t = 0.4987 s" in md.description
    n = ref.meta["grid"]["rows_on_grid"]
    names = ["q.spin", "qd.spin", "qdd.spin", "tau.spin"]
    result = fmpy.simulate_fmu(str(path), start_time=0.0, stop_time=n / RATE, output_interval=1.0 / RATE,
                               output=names)
    time = result["time"]
    assert len(time) == n + 1 and np.max(np.abs(time - np.arange(n + 1) / RATE)) <= 1e-12
    out = np.column_stack([result[v] for v in names])
    rows = np.column_stack([ref.q[:, 0], ref.qd[:, 0], ref.qdd[:, 0], ref.tau[:, 0]])
    played = np.vstack([rows[:n], rows[-1:]])  # rows 0..n-1 on time, then the end row
    assert np.max(np.abs(out - played)) < 1e-9  # the FMU spec: equal to the table at its samples
