"""The rerun dashboard: the written .rrd is verified by the rerun CLI and read back.

Read back with rerun's chunk reader (rerun.chunk.RrdReader, via rerun_dashboard.read_rrd); the
values are compared with the references' samples and with independent integrals.
"""

import subprocess

import numpy as np
import pytest

from motionopt.dashboard import paths, write_dashboard
from motionopt.dashboard.examples import swing_motion
from motionopt.dashboard.rerun_dashboard import (connect_dashboard, grpc_url, parse_address,
                                                 read_rrd, rerun_cli, serve_dashboard,
                                                 stop_server)
from motionopt.dashboard.robot3d import load_visual
from motionopt.core.errors import UserError
from motionopt.physics.numeric import reference_from_joint_motion

SCALARS = "Scalars:scalars"


def _pair(robot, samples=41, posture="crouch"):
    t, q, qd, qdd = swing_motion(robot, duration=2.0, samples=samples, posture=posture)
    on = reference_from_joint_motion(robot, t, q, qd, qdd, support="left_foot", friction=True,
                                     c_r=100.0)
    off = reference_from_joint_motion(robot, t, q, qd, qdd, support="left_foot", friction=False)
    return [("friction on", on), ("friction off", off)]


@pytest.fixture(scope="module")
def cases(mini_biped):
    return _pair(mini_biped)


@pytest.fixture(scope="module")
def rrd(cases, mini_biped, tmp_path_factory):
    out = tmp_path_factory.mktemp("dash") / "cmp.rrd"
    assert write_dashboard(cases, mini_biped, out, summaries={"friction on": {"iterations": 17}}) \
        == out
    return out


@pytest.fixture(scope="module")
def content(rrd):
    return read_rrd(rrd)


def _series(content, path):
    times, values = content[path][SCALARS]
    return times, np.array([v[0] for v in values])


def test_rrd_verifies_and_leaves_no_temp_file(rrd):
    run = subprocess.run([rerun_cli(), "rrd", "verify", str(rrd)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert [p.name for p in rrd.parent.iterdir()] == ["cmp.rrd"]


def test_blueprint_is_stored(rrd):
    from rerun.chunk import RrdReader

    reader = RrdReader(str(rrd))
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1


def test_entity_paths_of_both_cases(content, mini_biped):
    for slug in ("friction_on", "friction_off"):
        for joint in mini_biped.joint_names:
            for path in (paths.q(slug, joint), paths.tau(slug, joint), paths.power(slug, joint),
                         paths.tau_band(slug, joint, "low"), paths.tau_band(slug, joint, "high")):
                assert SCALARS in content[path], path
        for term in ("joule", "friction", "work", "total"):
            assert SCALARS in content[paths.energy(slug, term)]
        for q in ("fz", "ft", "cone_margin"):
            assert SCALARS in content[paths.contact(slug, "left_foot", q)]
        world = paths.world(slug)
        robot_entities = [p for p in content if p.startswith(f"{world}/robot/")]
        assert len(robot_entities) == len(load_visual(mini_biped).shapes)
        for p in (f"{world}/zmp", f"{world}/com", f"{world}/cop/left_foot",
                  f"{world}/support_polygon", f"{world}/soles/right_foot"):
            assert p in content, p
    assert "TextDocument:text" in content[paths.STUDY]


def test_joint_angles_equal_the_reference_samples(content, cases, mini_biped):
    for (label, ref), slug in zip(cases, ("friction_on", "friction_off")):
        for j, joint in enumerate(mini_biped.joint_names):
            times, values = _series(content, paths.q(slug, joint))
            np.testing.assert_allclose(times, ref.t, rtol=0, atol=1e-9)  # ns time stamps
            np.testing.assert_array_equal(values, ref.q[:, j])
            _, tau = _series(content, paths.tau(slug, joint))
            np.testing.assert_array_equal(tau, ref.tau[:, j])


def test_cumulative_energy_at_the_end(content, cases, mini_biped):
    act = mini_biped.actuators
    for (label, ref), slug in zip(cases, ("friction_on", "friction_off")):
        p = act.R / act.K_em**2 * ref.tau**2 + ref.tau * ref.qd
        total = float(np.sum(0.5 * (p[1:] + p[:-1]).sum(axis=1) * np.diff(ref.t)))
        _, logged = _series(content, paths.energy(slug, "total"))
        assert logged[0] == 0.0
        assert logged[-1] == pytest.approx(total, rel=1e-12)
        pf = (ref.tau_friction * ref.qd).sum(axis=1)
        fric = float(np.sum(0.5 * (pf[1:] + pf[:-1]) * np.diff(ref.t)))
        assert _series(content, paths.energy(slug, "friction"))[1][-1] == \
            pytest.approx(fric, rel=1e-12, abs=1e-12)
    assert _series(content, paths.energy("friction_off", "friction"))[1][-1] == 0.0


def test_robot_poses_follow_pinocchio(content, cases, mini_biped):
    import pinocchio as pin

    visual = load_visual(mini_biped)
    gdata = pin.GeometryData(visual.geometry_model)
    data = mini_biped.model.createData()
    ref = cases[0][1]
    k = len(ref.t) // 2
    q = mini_biped.configuration(ref.q[k], base=ref.base_pose[k])
    pin.framesForwardKinematics(mini_biped.model, data, q)
    pin.updateGeometryPlacements(mini_biped.model, data, visual.geometry_model, gdata)
    for shape in visual.shapes:
        path = f"{paths.world('friction_on')}/robot/{paths.part(shape.name)}"
        times, translations = content[path]["Transform3D:translation"]
        np.testing.assert_allclose(times, ref.t, atol=1e-9)
        # Translations are stored as float32: equal to 1e-6 m.
        np.testing.assert_allclose(translations[k][0], gdata.oMg[shape.index].translation,
                                   atol=1e-6)


def test_support_sole_stays_put_and_zmp_matches(content, cases):
    ref = cases[0][1]
    _, strips = content[f"{paths.world('friction_on')}/soles/left_foot"]["LineStrips3D:strips"]
    np.testing.assert_allclose(np.array(strips[0]), np.array(strips[-1]), atol=1e-9)
    _, zmp = content[f"{paths.world('friction_on')}/zmp"]["Points3D:positions"]
    ok = np.all(np.isfinite(ref.zmp), axis=1)
    np.testing.assert_allclose(np.array([z[0] for z in zmp]), ref.zmp[ok], atol=1e-6)  # float32


def test_text_panel_lists_cases_and_summaries(content):
    text = content[paths.STUDY]["TextDocument:text"][1][0][0]
    for needle in ("friction on", "friction off", "total energy", "worst limit ratio",
                   "iterations", "17"):
        assert needle in text


def test_without_robot_meshes(cases, mini_biped, tmp_path):
    out = write_dashboard(cases, mini_biped, tmp_path / "light.rrd", with_robot=False)
    content = read_rrd(out)
    assert not [p for p in content if "/robot/" in p]
    assert f"{paths.world('friction_on')}/zmp" in content


def test_fixed_base_robot_without_contacts(rotor, tmp_path):
    t = np.linspace(0, 1, 21)
    q = np.sin(np.pi * t)[:, None]
    ref = reference_from_joint_motion(rotor, t, q, np.pi * np.cos(np.pi * t)[:, None],
                                      -np.pi**2 * q, friction=False)
    content = read_rrd(write_dashboard([("only", ref)], rotor, tmp_path / "rotor.rrd"))
    np.testing.assert_array_equal(_series(content, paths.q("only", "spin"))[1], q[:, 0])
    assert not [p for p in content if "/contact/" in p]


def test_addresses():
    assert parse_address(None) == ("127.0.0.1", 9876)
    assert parse_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    assert parse_address("9001") == ("127.0.0.1", 9001)
    assert parse_address("[::1]:9002") == ("::1", 9002)
    assert grpc_url("localhost:9003") == "rerun+http://localhost:9003/proxy"
    assert grpc_url("rerun+http://h:1/proxy") == "rerun+http://h:1/proxy"
    with pytest.raises(UserError, match="port"):
        parse_address("host:http")


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening_addresses(port: int) -> set[str]:
    """Local IPv4 addresses listening on `port`, from /proc/net/tcp (state 0A = LISTEN)."""
    out = set()
    with open("/proc/net/tcp") as fh:
        for line in fh.readlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            ip_hex, port_hex = local.split(":")
            if int(port_hex, 16) == port and state == "0A":
                out.add(".".join(str(int(ip_hex[i:i + 2], 16)) for i in (6, 4, 2, 0)))
    return out


@pytest.mark.skipif(not __import__("os").path.exists("/proc/net/tcp"), reason="Linux only")
def test_serve_binds_localhost_and_accepts_a_sender(cases, mini_biped):
    port = _free_port()
    proc, url = serve_dashboard(cases, mini_biped, bind=str(port), with_robot=False, wait=False)
    try:
        assert url == f"rerun+http://127.0.0.1:{port}/proxy"
        assert _listening_addresses(port) == {"127.0.0.1"}
        assert connect_dashboard(cases, mini_biped, str(port), with_robot=False) == url
    finally:
        stop_server(proc)
    assert proc.returncode is not None


@pytest.mark.skipif(not __import__("os").path.exists("/proc/net/tcp"), reason="Linux only")
def test_web_serves_the_viewer_and_the_data_on_localhost(cases, mini_biped):
    from urllib.parse import parse_qs, urlsplit
    from urllib.request import urlopen

    grpc_port, web_port = _free_port(), _free_port()
    proc, url = serve_dashboard(cases, mini_biped, bind=str(grpc_port), with_robot=False, wait=False,
                                web_port=web_port)
    try:
        parts = urlsplit(url)
        assert (parts.scheme, parts.hostname, parts.port) == ("http", "127.0.0.1", web_port)
        assert parse_qs(parts.query)["url"] == [f"rerun+http://127.0.0.1:{grpc_port}/proxy"]
        assert _listening_addresses(grpc_port) == {"127.0.0.1"} == _listening_addresses(web_port)
        with urlopen(url, timeout=300) as page:  # the web viewer's page, served over HTTP
            assert page.status == 200 and b"<canvas" in page.read().lower()
        # the data server holds the recording: a second sender is accepted too
        assert connect_dashboard(cases, mini_biped, str(grpc_port), with_robot=False).endswith(f":{grpc_port}/proxy")
    finally:
        stop_server(proc)
    assert proc.returncode is not None


def test_web_port_must_differ_from_the_data_port(cases, mini_biped):
    with pytest.raises(UserError, match="must be in 1..65535 and differ"):
        serve_dashboard(cases, mini_biped, bind="9876", web_port=9876, wait=False)


def test_connect_without_viewer_is_a_user_error(cases, mini_biped):
    with pytest.raises(UserError, match="no rerun viewer"):
        connect_dashboard(cases, mini_biped, str(_free_port()), with_robot=False)


def test_talos_meshes(talos, tmp_path):
    """Once on the full-size robot: every visual is a mesh from example-robot-data, mirrored
    right-side meshes keep outward triangles, and the .rrd holds them."""
    visual = load_visual(talos)
    assert not visual.skipped
    meshes = [s for s in visual.shapes if s.kind == "mesh"]
    assert len(meshes) >= 40
    for shape in meshes:
        v = shape.vertices.astype(float)
        tri = shape.triangles.astype(int)
        # Signed volume of the closed mesh: positive when triangles wind outwards.
        volume = np.einsum("ij,ij->i", v[tri[:, 0]], np.cross(v[tri[:, 1]], v[tri[:, 2]])).sum()
        assert volume > 0, shape.name
    out = write_dashboard(_pair(talos, samples=5, posture="half_sitting"), talos,
                          tmp_path / "talos.rrd")
    content = read_rrd(out)
    name = next(s for s in meshes if "leg_right" in s.name)
    mesh = content[f"{paths.world('friction_on')}/robot/{paths.part(name.name)}"]
    assert len(mesh["Mesh3D:vertex_positions"][1][0]) == len(name.vertices)


# ---- the first view: blueprint against the recording ------------------------------------------
def _blueprint_rows(rrd, component):
    """Entity path -> values of one blueprint component, from the .rrd's blueprint store."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(rrd))
    out = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        if component in batch.schema.names:
            out[chunk.entity_path] = batch.column(component).to_pylist()
    return out


def test_the_file_opens_on_the_motions_timeline(rrd):
    """Without it the viewer opens on log_time, where no series has data (issue 12's bug)."""
    timelines = _blueprint_rows(rrd, "TimePanelBlueprint:timeline")
    assert list(timelines.values()) == [[["time"]]]


def test_every_time_series_panel_names_data_on_that_timeline(rrd, content):
    names = _blueprint_rows(rrd, "ViewBlueprint:class_identifier")
    series_views = {path for path, rows in names.items() if rows[-1] == ["TimeSeries"]}
    queries = _blueprint_rows(rrd, "ViewContents:query")
    assert len(series_views) >= 40
    for view in series_views:
        (query,) = queries[f"{view}/ViewContents"][-1:]
        assert query, view
        for entity in query:
            times, values = content[entity][SCALARS]
            assert len(values) >= 2 and np.all(np.isfinite(times)), (view, entity)  # on "time"


# ---- the simulated motion drawn over the reference ----------------------------------------------
@pytest.fixture(scope="module")
def simulated(cases):
    from motionopt.dashboard.examples import perturbed_motion

    return perturbed_motion(cases[0][1], lag=0.1, tilt=0.3, oversample=3)


@pytest.fixture(scope="module")
def overlay(cases, simulated, mini_biped, tmp_path_factory):
    """A run folder with reference.npz + simulated.npz, loaded like the CLI does, and its .rrd."""
    from motionopt.dashboard.series import load_case

    folder = tmp_path_factory.mktemp("run") / "kick"
    folder.mkdir()
    cases[0][1].save(folder / "reference.npz")
    simulated.save(folder / "simulated.npz")
    case = load_case(folder)
    out = write_dashboard([case, cases[1]], mini_biped, folder.parent / "overlay.rrd")
    return case, out, read_rrd(out)


def test_a_run_folders_simulated_npz_is_loaded(overlay, simulated):
    case, _, _ = overlay
    assert case.label == "kick" and case.simulated is not None
    assert case.simulated.equals(simulated) and case.simulated.meta["source"] == "simulation"


def test_simulated_joint_series_are_the_simulated_samples(overlay, simulated, mini_biped):
    _, _, content = overlay
    for j, joint in enumerate(mini_biped.joint_names):
        times, q = _series(content, paths.simulated_q("kick", joint))
        np.testing.assert_allclose(times, simulated.t, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(q, simulated.q[:, j])
        np.testing.assert_array_equal(_series(content, paths.simulated_tau("kick", joint))[1], simulated.tau[:, j])
    assert paths.simulated_q("friction_off", "left_knee") not in content  # only the case that has one


def test_simulated_robot_follows_pinocchio_in_the_cases_3d_view(overlay, simulated, mini_biped):
    import pinocchio as pin

    _, _, content = overlay
    visual = load_visual(mini_biped)
    gdata = pin.GeometryData(visual.geometry_model)
    data = mini_biped.model.createData()
    k = len(simulated.t) - 1  # the last sample, where the stand-in has tipped most
    q = mini_biped.configuration(simulated.q[k], base=simulated.base_pose[k])
    pin.framesForwardKinematics(mini_biped.model, data, q)
    pin.updateGeometryPlacements(mini_biped.model, data, visual.geometry_model, gdata)
    world = paths.simulated_world("kick")
    assert world.startswith(paths.world("kick") + "/")  # inside the case's 3D view
    for shape in visual.shapes:
        times, translations = content[f"{world}/robot/{paths.part(shape.name)}"]["Transform3D:translation"]
        assert times[-1] == pytest.approx(simulated.t[-1], abs=1e-9)
        np.testing.assert_allclose(translations[-1][0], gdata.oMg[shape.index].translation, atol=1e-6)


def test_simulated_curves_join_the_joint_panels_and_the_text_says_how_far(overlay, simulated, cases):
    _, rrd, content = overlay
    queries = _blueprint_rows(rrd, "ViewContents:query")
    knee = [q[-1] for q in queries.values() if paths.q("kick", "left_knee") in q[-1]]
    assert len(knee) == 1 and paths.simulated_q("kick", "left_knee") in knee[0]
    torque = [q[-1] for q in queries.values() if paths.tau("kick", "left_knee") in q[-1]]
    assert len(torque) == 1 and paths.simulated_tau("kick", "left_knee") in torque[0]
    text = content[paths.STUDY]["TextDocument:text"][1][0][0]
    # independent: the reference's q at the simulated times by linear interpolation
    ref = cases[0][1]
    err = np.abs(simulated.q - np.column_stack([np.interp(simulated.t, ref.t, ref.q[:, j])
                                                for j in range(ref.q.shape[1])]))
    i, j = np.unravel_index(np.argmax(err), err.shape)
    from motionopt.dashboard.series import format_value

    row = [line for line in text.splitlines() if line.startswith("| kick | simulation |")]
    assert len(row) == 1 and f"| {format_value(err[i, j])} |" in row[0]
    assert ref.joint_names[j] in row[0]
    assert text.index("## Simulated motions") < text.index("## Definitions")


def test_a_plant_rate_simulation_is_drawn_at_most_400_poses(cases, mini_biped, tmp_path):
    from dataclasses import replace as with_fields

    from motionopt.dashboard.examples import perturbed_motion
    from motionopt.dashboard.rerun_dashboard import SIMULATED_3D_SAMPLES
    from motionopt.dashboard.series import Case

    dense = perturbed_motion(cases[0][1], oversample=50)  # 1001 samples, like a 1 ms plant over 1 s
    case = with_fields(Case("dense", cases[0][1]), simulated=dense)
    content = read_rrd(write_dashboard([case], mini_biped, tmp_path / "dense.rrd"))
    shape = load_visual(mini_biped).shapes[0]
    times, _ = content[f"{paths.simulated_world('dense')}/robot/{paths.part(shape.name)}"]["Transform3D:translation"]
    assert len(times) <= SIMULATED_3D_SAMPLES and times[-1] == pytest.approx(dense.t[-1], abs=1e-9)
    assert len(_series(content, paths.simulated_q("dense", "left_knee"))[1]) == len(dense.t)  # curves: all
