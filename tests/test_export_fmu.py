"""FMI 2.0 / 3.0 trajectory-source FMUs: validation, playback against the table (an independent
numpy twin of the interpolation), parameters, bad resource files, source-only FMUs and rebuilds.

One binary FMU per FMI version for the module (built into a temporary cache), plus small extra
builds where a test needs another table.
"""

from __future__ import annotations

import shutil
import zipfile
from contextlib import contextmanager
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from motionopt.core.errors import UserError
from motionopt.export import export_reference
from motionopt.export.fmu.build import build_fmu, compile_binary, fmu_files
from motionopt.export.fmu.description import describe, fmi_name
from motionopt.export.fmu.table import HEADER, decode_table, encode_table
from test_export_data import JOINTS, make_reference

VERSIONS = (2, 3)
ENUM = {"hold": 1, "loop": 2, "linear": 1, "hermite": 2}


@pytest.fixture(scope="module")
def cache(private_cache_dir):
    """All FMU builds of this module go into a private cache folder."""
    return private_cache_dir


@pytest.fixture(scope="module")
def reference():
    return make_reference(n=41, duration=2.0, t0=0.5)  # uniform, dt = 0.05 s


@pytest.fixture(scope="module")
def fmus(cache, reference, tmp_path_factory):
    """{2: path, 3: path} built once; defaults hermite / hold / offset 0."""
    out = tmp_path_factory.mktemp("fmus")
    paths = export_reference(reference, out, ["fmu2", "fmu3"])
    return dict(zip(VERSIONS, paths))


# ---- an independent twin of the specified interpolation --------------------------------------
def table_signals(ref):
    """(names, values (N, m), slope source) of the FMU outputs, built from the spec, not the code."""
    names, cols, deriv = [], [], []
    for fld in ("q", "qd", "qdd", "tau"):
        for i, j in enumerate(ref.joint_names):
            names.append(f"{fld}.{j}")
            cols.append(getattr(ref, fld)[:, i])
            deriv.append({"q": ref.qd, "qd": ref.qdd}.get(fld, None))
            if deriv[-1] is not None:
                deriv[-1] = deriv[-1][:, i]
    for c, w in ref.wrenches.items():
        for i, s in enumerate(("fx", "fy", "fz", "mx", "my", "mz")):
            names.append(f"f.{c}.{s}")
            cols.append(w[:, i])
            deriv.append(None)
    return names, np.column_stack(cols), deriv


def twin(ref, times, kind="hermite", end="hold", offset=0.0):
    """Expected outputs at `times`: (len(times), m)."""
    _, y, deriv = table_signals(ref)
    t = ref.t
    tau = np.asarray(times, dtype=float) - offset
    if end == "loop":
        period = t[-1] - t[0]
        after = tau >= t[-1]
        tau = np.where(after, t[0] + np.mod(tau - t[0], period), tau)
    tau = np.clip(tau, t[0], t[-1])
    k = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, len(t) - 2)
    h = t[k + 1] - t[k]
    s = ((tau - t[k]) / h)[:, None]
    h = h[:, None]
    if kind == "linear":
        return (1 - s) * y[k] + s * y[k + 1]
    m = np.column_stack([d if d is not None else np.gradient(y[:, j], t, edge_order=1)
                         for j, d in enumerate(deriv)])
    return ((2 * s**3 - 3 * s**2 + 1) * y[k] + (s**3 - 2 * s**2 + s) * h * m[k]
            + (-2 * s**3 + 3 * s**2) * y[k + 1] + (s**3 - s**2) * h * m[k + 1])


def simulate(path, ref, *, interval, start=None, stop=None, **params):
    names, _, _ = table_signals(ref)
    values = {"interpolation": ENUM[params.pop("interpolation", "hermite")],
              "end_behaviour": ENUM[params.pop("end", "hold")], "time_offset": params.pop("offset", 0.0)}
    assert not params
    result = fmpy.simulate_fmu(str(path), start_time=ref.t[0] if start is None else start,
                               stop_time=ref.t[-1] if stop is None else stop, output_interval=interval,
                               start_values=values, output=names)
    return result["time"], np.column_stack([result[n] for n in names])


# ---- validation and description -----------------------------------------------------------------
@pytest.mark.parametrize("version", VERSIONS)
def test_validate_fmu_finds_no_problem(fmus, version):
    assert validate_fmu(str(fmus[version])) == []


@pytest.mark.parametrize("version", VERSIONS)
def test_variables_value_references_and_config_come_from_one_description(fmus, reference, version):
    md = read_model_description(str(fmus[version]))
    desc = describe(reference, version)
    by_name = {v.name: v for v in md.modelVariables}
    names, _, _ = table_signals(reference)
    assert [v.name for v in desc.outputs] == names  # documented mapping q:<joint> -> q.<joint>
    for v in desc.outputs:
        assert by_name[v.name].valueReference == v.vr and by_name[v.name].causality == "output"
    assert by_name["q.leg_left_1_joint"].unit == "rad" and by_name["tau.torso_1_joint"].unit == "N.m"
    assert by_name["f.left_sole.mz"].unit == "N.m"
    assert by_name["time_offset"].start == "0.0" and by_name["end_behaviour"].start == "1"
    assert by_name["interpolation"].start == "2"
    header = zipfile.ZipFile(fmus[version]).read("sources/mo_config.h").decode()
    assert f"#define MO_N_OUTPUTS {len(names)}" in header
    assert desc.token in header and (md.guid == desc.token)
    # Hermite slope of q.<j> is qd.<j>, of qd.<j> is qdd.<j>; others finite differences
    assert desc.outputs[0].derivative == len(JOINTS) and desc.outputs[len(JOINTS)].derivative == 2 * len(JOINTS)
    assert all(v.derivative == -1 for v in desc.outputs[2 * len(JOINTS):])


def test_names_that_are_not_identifiers_are_quoted_and_xml_escaped(cache, tmp_path):
    joints = ("hip yaw", "knee<&>", "it's \"q\"", "ankle\\x")
    ref = make_reference(n=5, joints=joints, contacts=("foot & toe",))
    path = build_fmu(ref, tmp_path / "odd.fmu", version=3, source_only=True)
    assert validate_fmu(str(path)) == []
    names = [v.name for v in read_model_description(str(path)).modelVariables]
    assert "q.'hip yaw'" in names and "q.'knee<&>'" in names
    assert "q.'it\\'s \\\"q\\\"'" in names and "q.'ankle\\\\x'" in names
    assert "f.'foot & toe'.fz" in names
    assert fmi_name("q", "leg_left_1_joint") == "q.leg_left_1_joint"
    assert validate_fmu(str(build_fmu(ref, tmp_path / "odd2.fmu", version=2, source_only=True))) == []


# ---- playback -----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["linear", "hermite"])
@pytest.mark.parametrize("version", VERSIONS)
def test_outputs_equal_the_table_at_its_sample_times(fmus, reference, version, kind):
    time, out = simulate(fmus[version], reference, interval=0.05, interpolation=kind)
    _, table, _ = table_signals(reference)
    assert np.allclose(time, reference.t, rtol=0, atol=1e-12)
    err = np.max(np.abs(out - table))
    assert err < 1e-9, err  # spec: equal to the table at its sample times to 1e-9


@pytest.mark.parametrize("version", VERSIONS)
def test_linear_gives_the_exact_midpoint(fmus, reference, version):
    time, out = simulate(fmus[version], reference, interval=0.025, interpolation="linear")
    _, table, _ = table_signals(reference)
    mid = 0.5 * (table[:-1] + table[1:])
    assert np.max(np.abs(out[1::2] - mid)) < 1e-12  # rounding of y0 + s (y1 - y0) only


@pytest.mark.parametrize("version", VERSIONS)
def test_hermite_between_samples_matches_numpy_hermite(fmus, reference, version):
    time, out = simulate(fmus[version], reference, interval=0.05 / 8, interpolation="hermite")
    expected = twin(reference, time, "hermite")
    assert np.max(np.abs(out - expected)) < 1e-9
    # and it is a better interpolant than linear for the smooth joint positions
    n = len(reference.joint_names)
    truth = make_reference(n=len(time), duration=2.0, t0=0.5).q  # same analytic q on the fine grid
    assert np.max(np.abs(out[:, :n] - truth)) < 0.2 * np.max(np.abs(twin(reference, time, "linear")[:, :n] - truth))


@pytest.mark.parametrize("version", VERSIONS)
def test_hermite_on_a_non_uniform_grid(cache, tmp_path, version):
    ref = make_reference(n=25, duration=1.5, jitter=0.35)
    path = build_fmu(ref, tmp_path / "jitter.fmu", version=version)
    md = read_model_description(str(path))
    names, _, _ = table_signals(ref)
    vrs = [next(v.valueReference for v in md.modelVariables if v.name == n) for n in names]
    times = np.sort(np.concatenate([ref.t, 0.5 * (ref.t[:-1] + ref.t[1:]), ref.t[:-1] + 0.2 * np.diff(ref.t)]))
    out = play(path, md, times, vrs)
    assert np.max(np.abs(out - twin(ref, times, "hermite"))) < 1e-9


def play(path, md, times, vrs):
    """Step an FMU through arbitrary `times` with fmpy's low-level API; outputs (len, len(vrs))."""
    unzipdir = fmpy.extract(str(path))
    try:
        fmu = fmpy.instantiate_fmu(unzipdir, md, fmi_type="CoSimulation")
        v2 = md.fmiVersion == "2.0"
        if v2:
            fmu.setupExperiment(startTime=times[0])
            fmu.enterInitializationMode()
        else:
            fmu.enterInitializationMode(startTime=times[0])
        fmu.exitInitializationMode()
        get = fmu.getReal if v2 else fmu.getFloat64
        rows = [get(vrs)]
        for a, b in zip(times[:-1], times[1:]):
            fmu.doStep(a, b - a)
            rows.append(get(vrs))
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    return np.array(rows)


@pytest.mark.parametrize("version", VERSIONS)
def test_hold_after_the_end(fmus, reference, version):
    time, out = simulate(fmus[version], reference, interval=0.05, stop=reference.t[-1] + 0.5)
    _, table, _ = table_signals(reference)
    after = time > reference.t[-1] + 1e-9
    assert after.sum() == 10
    assert np.array_equal(out[after], np.repeat(table[-1:], after.sum(), axis=0))


@pytest.mark.parametrize("version", VERSIONS)
def test_loop_repeats_the_table(fmus, reference, version):
    period = reference.t[-1] - reference.t[0]
    time, out = simulate(fmus[version], reference, interval=0.025, stop=reference.t[-1] + 1.25 * period,
                         end="loop", interpolation="linear")
    assert np.max(np.abs(out - twin(reference, time, "linear", end="loop"))) < 1e-9
    first = 2 * (len(reference.t) - 1)  # index of t0 + period on the 0.025 s grid
    assert np.max(np.abs(out[first:first + 40] - out[:40])) < 1e-9  # second lap = first lap


@pytest.mark.parametrize("version", VERSIONS)
def test_time_offset_delays_the_table(fmus, reference, version):
    time, out = simulate(fmus[version], reference, interval=0.025, start=0.0,
                         stop=reference.t[-1] + 0.7, offset=0.3, interpolation="hermite")
    assert np.max(np.abs(out - twin(reference, time, "hermite", offset=0.3))) < 1e-9
    _, table, _ = table_signals(reference)
    before = time <= reference.t[0] + 0.3
    assert np.array_equal(out[before], np.repeat(table[:1], before.sum(), axis=0))  # first sample held


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("values, reason", [({"end_behaviour": 7}, "end_behaviour must be 1 (hold) or 2 (loop)"),
                                            ({"interpolation": 0}, "interpolation must be 1 (linear) or 2"),
                                            ({"time_offset": float("nan")}, "time_offset must be finite")])
def test_bad_parameter_values_are_rejected_by_the_fmu(fmus, reference, version, values, reason):
    messages = []
    with pytest.raises(fmpy.fmi1.FMICallException):
        fmpy.simulate_fmu(str(fmus[version]), start_values=values, stop_time=reference.t[-1],
                          logger=lambda *args: messages.append(args[-1].decode()))
    assert any(reason in m for m in messages), messages


# ---- strict to the standards (FMI 2.0.5 section 4.2.2, FMI 3.0 section 4.2.1) -----------------------
@contextmanager
def stepping(path, start=0.0):
    """(fmu, model description, log lines) of an fmpy instance in step mode at time `start`."""
    md = read_model_description(str(path))
    unzipdir = fmpy.extract(str(path))
    messages = []
    if md.fmiVersion == "2.0":
        def logger(env, name, status, category, message):
            messages.append(message.decode())
    else:
        def logger(env, status, category, message):
            messages.append(message.decode())
    fmu = fmpy.instantiate_fmu(unzipdir, md, fmi_type="CoSimulation", logger=logger)
    try:
        if md.fmiVersion == "2.0":
            fmu.setupExperiment(startTime=start)
            fmu.enterInitializationMode()
        else:
            fmu.enterInitializationMode(startTime=start)
        fmu.exitInitializationMode()
        yield fmu, md, messages
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)


def _refused(call, messages, text):
    """`call` raises fmpy's error with status Error, and the FMU logged a line containing `text`."""
    with pytest.raises(fmpy.fmi1.FMICallException) as err:
        call()
    assert err.value.status == 3, err.value  # fmi2Error == fmi3Error == 3
    assert any(text in m for m in messages), messages


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("steps", [[(0.0, 0.1), (0.05, 0.01)],  # back
                                   [(0.0, 0.1), (0.2, 0.01)],  # forward
                                   [(0.3, 0.01)]],  # first step away from the start time
                         ids=["back", "forward", "first"])
def test_a_step_from_another_time_than_the_current_one_is_an_error(fmus, version, steps):
    with stepping(fmus[version], start=0.0) as (fmu, _md, messages):
        for point, size in steps[:-1]:
            fmu.doStep(point, size)
        _refused(lambda: fmu.doStep(*steps[-1]), messages, "is not the current time")
        # the instance is in its error state: even the right step is refused now
        _refused(lambda: fmu.doStep(sum(steps[0]), 0.1), messages, "a previous step failed")


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("size", [0.0, -0.01])
def test_a_step_size_that_is_not_positive_is_an_error(fmus, version, size):
    with stepping(fmus[version], start=0.5) as (fmu, _md, messages):
        fmu.doStep(0.5, 0.05)
        _refused(lambda: fmu.doStep(0.55, size), messages, "step size must be > 0")


@pytest.mark.parametrize("version", VERSIONS)
def test_steps_on_an_importers_start_plus_k_h_grid_are_accepted(fmus, version):
    """Points computed as start + k h differ from our t + h by rounding only: accepted."""
    start, h, n = 0.5, 0.001, 1500
    with stepping(fmus[version], start=start) as (fmu, md, _messages):
        for k in range(n):
            a, b = start + k * h, start + (k + 1) * h
            fmu.doStep(a, b - a)
        if version == 3:
            assert fmu.getFloat64([0])[0] == pytest.approx(start + n * h, abs=1e-12)


def test_fmi2_serves_no_value_reference_its_description_does_not_declare(fmus):
    with stepping(fmus[2]) as (fmu, md, messages):
        assert 0 not in {v.valueReference for v in md.modelVariables}
        _refused(lambda: fmu.getReal([0]), messages, "no Real variable with value reference 0")


def test_fmi3_time_is_the_declared_independent_variable(fmus):
    with stepping(fmus[3], start=0.5) as (fmu, md, _messages):
        time = next(v for v in md.modelVariables if v.valueReference == 0)
        assert (time.name, time.causality) == ("time", "independent")
        fmu.doStep(0.5, 0.25)
        assert fmu.getFloat64([0]) == [0.75]


def test_fmi3_outputs_declare_what_they_depend_on(fmus, reference):
    """Step Mode: time only (parameters are fixed by then); Initialization Mode: time and the
    parameters. An empty list (which claimed no dependency at all) is gone."""
    md = read_model_description(str(fmus[3]))
    by_vr = {v.valueReference: v for v in md.modelVariables}
    params = [by_vr[vr] for vr in (1, 2, 3)]
    assert [p.name for p in params] == ["time_offset", "end_behaviour", "interpolation"]
    assert len(md.outputs) == len(table_signals(reference)[0])
    for unknown in md.outputs:
        assert unknown.dependencies == [by_vr[0]], unknown.variable.name
    for unknown in md.initialUnknowns:
        assert unknown.dependencies == [by_vr[0], *params], unknown.variable.name
    # and they really do depend on each: outputs move with time and with every parameter
    names, _, _ = table_signals(reference)
    base = simulate(fmus[3], reference, interval=0.0125, start=2.3, stop=2.6)[1]  # between samples, past the end
    for params in ({"offset": 0.2}, {"end": "loop"}, {"interpolation": "linear"}):
        other = simulate(fmus[3], reference, interval=0.0125, start=2.3, stop=2.6, **params)[1]
        assert np.max(np.abs(other - base)) > 1e-3, params
    assert np.max(np.abs(base[1] - base[0])) > 1e-3


# ---- the C code never trusts its resource file ------------------------------------------------------
def _good_table(reference):
    _, table, _ = table_signals(reference)
    return np.column_stack([reference.t, table])


def _corruptions(reference):
    good = _good_table(reference)
    blob = encode_table(good)
    nan = good.copy()
    nan[7, 3] = np.nan
    inf_time = good.copy()
    inf_time[3, 0] = np.inf
    back = good.copy()
    back[10, 0] = back[9, 0]
    return {
        "empty": (b"", "empty"),
        "short header": (blob[:10], "truncated"),
        "truncated data": (blob[:-5], "truncated"),
        "trailing bytes": (blob + b"\0" * 8, "trailing"),
        "bad magic": (b"NOTATABL" + blob[8:], "magic"),
        "version": (blob[:8] + (2).to_bytes(4, "little") + blob[12:], "version"),
        "wrong columns": (encode_table(good[:, :-1]), "columns"),
        "no rows": (HEADER.pack(b"MOTIONTB", 1, 0, good.shape[1], 0), "no rows"),
        "huge rows": (HEADER.pack(b"MOTIONTB", 1, 0xFFFFFFFF, good.shape[1], 0) + blob[24:], "too large"),
        "nan value": (encode_table(nan), "not finite"),
        "infinite time": (encode_table(inf_time), "not finite"),
        "non-increasing time": (encode_table(back), "not strictly increasing"),
    }


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("case", list(_corruptions(make_reference(n=41, duration=2.0, t0=0.5))))
def test_bad_table_makes_instantiation_fail_with_a_logged_error(fmus, reference, version, case, tmp_path):
    blob, reason = _corruptions(reference)[case]
    unzipdir = tmp_path / "fmu"
    with zipfile.ZipFile(fmus[version]) as zf:
        zf.extractall(unzipdir)
    (unzipdir / "resources" / "table.motab").write_bytes(blob)
    messages = []
    if version == 2:
        def logger(env, name, status, category, message):
            messages.append(message.decode())
    else:
        def logger(env, status, category, message):
            messages.append(message.decode())
    with pytest.raises(Exception, match="[Ii]nstantiate"):
        fmpy.simulate_fmu(str(unzipdir), stop_time=reference.t[-1], logger=logger)
    assert any(reason in m for m in messages), messages
    assert any("table.motab" in m for m in messages)
    with pytest.raises(ValueError):  # the Python reader agrees
        decode_table(blob, columns=_good_table(reference).shape[1])


@pytest.mark.parametrize("version", VERSIONS)
def test_unusual_unzip_folder_names_are_found(fmus, reference, version, tmp_path):
    """FMI 2 passes a percent-encoded file URI, FMI 3 a native path: spaces, '%', '#', non-ASCII."""
    unzipdir = tmp_path / "a dir %41 #1 é"
    with zipfile.ZipFile(fmus[version]) as zf:
        zf.extractall(unzipdir)
    time, out = simulate(unzipdir, reference, interval=0.05)
    _, table, _ = table_signals(reference)
    assert np.max(np.abs(out - table)) < 1e-9


@pytest.mark.parametrize("version", VERSIONS)
def test_missing_table_fails_cleanly(fmus, reference, version, tmp_path):
    unzipdir = tmp_path / "fmu"
    with zipfile.ZipFile(fmus[version]) as zf:
        zf.extractall(unzipdir)
    (unzipdir / "resources" / "table.motab").unlink()
    with pytest.raises(Exception):
        fmpy.simulate_fmu(str(unzipdir), stop_time=reference.t[-1], logger=lambda *a: None)


def test_python_table_codec_round_trips(reference):
    good = _good_table(reference)
    assert np.array_equal(decode_table(encode_table(good)), good)


# ---- building ----------------------------------------------------------------------------------
@pytest.mark.parametrize("version", VERSIONS)
def test_fmu_layout(fmus, version):
    names = set(zipfile.ZipFile(fmus[version]).namelist())
    platform = fmpy.platform if version == 2 else fmpy.platform_tuple
    assert {"modelDescription.xml", "resources/table.motab", "sources/mo_config.h", "sources/mo_model.c",
            "sources/mo_table.c", f"sources/mo_fmi{version}.c", "sources/README.md",
            f"binaries/{platform}/testbot_reference.so"} <= names
    assert ("sources/buildDescription.xml" in names) == (version == 3)
    if version == 2:
        md = read_model_description(str(fmus[version]))
        assert md.buildConfigurations[0].sourceFileSets[0].sourceFiles == ["mo_fmi2.c", "mo_model.c", "mo_table.c"]


@pytest.mark.parametrize("version", VERSIONS)
def test_source_only_fmu_has_no_binary_and_validates(cache, reference, version, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/compiler")  # not needed for source-only
    path = export_reference(reference, tmp_path, [f"fmu{version}"], source_only=True)[0]
    names = zipfile.ZipFile(path).namelist()
    assert not any(n.startswith("binaries/") for n in names)
    assert f"sources/mo_fmi{version}.c" in names
    assert validate_fmu(str(path)) == []


def test_without_a_compiler_a_one_line_user_error(cache, reference, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/compiler")
    with pytest.raises(UserError) as err:
        export_reference(reference, tmp_path, ["fmu2"])
    assert "\n" not in str(err.value) and "--source-only" in str(err.value)
    assert not list(tmp_path.iterdir())  # nothing half-written
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))  # no cc, gcc or clang
    with pytest.raises(UserError, match="no C compiler"):
        export_reference(reference, tmp_path, ["fmu3"])


def test_builds_are_cached_by_content_hash(cache, reference, tmp_path):
    desc = describe(reference, 2)
    files = fmu_files(desc)
    sources = {n[8:]: c for n, c in files.items() if n.startswith("sources/") and n.endswith((".c", ".h"))}
    first = compile_binary(desc, sources)
    mtime = first.stat().st_mtime_ns
    assert compile_binary(desc, sources) == first and first.stat().st_mtime_ns == mtime  # reused
    assert cache in first.parents and Path(__file__).resolve().parents[1] not in first.parents
    other = describe(make_reference(n=11), 2)  # another table -> another token -> another entry
    other_sources = {n[8:]: c for n, c in fmu_files(other).items()
                     if n.startswith("sources/") and n.endswith((".c", ".h"))}
    assert compile_binary(other, other_sources).parent != first.parent


def test_same_reference_gives_the_same_fmu_bytes(fmus, reference, tmp_path):
    again = export_reference(reference, tmp_path, ["fmu2"])[0]
    assert again.read_bytes() == fmus[2].read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reference_fmi2.fmu"]  # no temp file left


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed (fmpy.build needs it)")
@pytest.mark.parametrize("version", VERSIONS)
def test_an_importer_can_rebuild_from_sources(cache, reference, version, tmp_path):
    """fmpy.build (CMake) compiles sources/ alone, as listed in the FMU, into a working binary."""
    from fmpy.build import build_platform_binary

    path = build_fmu(reference, tmp_path / "src.fmu", version=version, source_only=True)
    unzipdir = tmp_path / "unzipped"
    with zipfile.ZipFile(path) as zf:
        zf.extractall(unzipdir)
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "build")
    time, out = simulate(unzipdir, reference, interval=0.025)
    assert np.max(np.abs(out - twin(reference, time, "hermite"))) < 1e-9
