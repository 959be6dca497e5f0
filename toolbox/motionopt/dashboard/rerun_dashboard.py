"""Record a comparison of motions to rerun: a `.rrd` file, a served stream, or a running viewer.

Entity paths are listed in `paths.py`, the layout in `blueprint.py`. Every time series is sent as
columns (`send_columns`, one call per entity), static geometry and styles with `log(static=True)`.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
import uuid
from pathlib import Path

import numpy as np

from ..core.atomic import atomic_path
from ..core.errors import UserError
from . import paths
from .blueprint import build_blueprint
from .robot3d import body_positions, load_visual, shape_poses
from .series import (ENERGY_LABELS, ENERGY_TERMS, RATIO_KINDS, Case, CaseSeries, as_cases,
                     case_color, compute_all, format_value, joint_tracking_error, readable)
from .text import summary_markdown, table

APPLICATION_ID = "motionopt_dashboard"
GREY = (150, 150, 150)
FORCE_LENGTH = 0.5  # [m] drawn length of a contact force equal to the robot's weight


def _lighter(color, amount=0.5):
    return tuple(int(round(c + (255 - c) * amount)) for c in color)


def _tint(rgba01, color, amount=0.45, alpha=None):
    """A visual's URDF colour mixed with the case colour, so each robot shows its case."""
    rgb = np.asarray(rgba01[:3], float) * 255.0
    mixed = (1 - amount) * rgb + amount * np.asarray(color, float)
    return [int(round(c)) for c in mixed] + [int(round(255 * (rgba01[3] if alpha is None else alpha)))]


class _Logger:
    def __init__(self, rec, robot):
        import rerun as rr

        self.rr = rr
        self.rec = rec
        self.robot = robot

    def scalars(self, path: str, t: np.ndarray, values: np.ndarray, *, color, name: str,
                width: float = 2.0):
        rr = self.rr
        self.rec.log(path, rr.SeriesLines(colors=[color], names=[name], widths=[width]), static=True)
        self.rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                              columns=rr.Scalars.columns(scalars=np.asarray(values, float)))

    def points(self, path: str, t: np.ndarray, positions: np.ndarray, *, color, radius: float,
               label: str | None = None):
        """One point per sample; samples where the point is undefined (NaN) show nothing."""
        rr = self.rr
        ok = np.all(np.isfinite(positions), axis=1)
        static = {"colors": [color], "radii": [radius]}
        if label:
            static.update(labels=[label], show_labels=False)
        self.rec.log(path, rr.Points3D.from_fields(**static), static=True)
        cols = rr.Points3D.columns(positions=positions[ok]).partition(ok.astype(int))
        self.rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                              columns=cols)

    def poses(self, path: str, t: np.ndarray, pose7: np.ndarray):
        rr = self.rr
        self.rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                              columns=rr.Transform3D.columns(translation=pose7[:, :3],
                                                             quaternion=pose7[:, 3:]))


def _log_robot(log: _Logger, root: str, t: np.ndarray, color, visual, poses, *, alpha=None):
    """Every visual of the robot under `root`/robot, posed over time `t`, tinted with `color`."""
    rr, rec = log.rr, log.rec
    for shape, pose in zip(visual.shapes, poses):
        path = f"{root}/robot/{paths.part(shape.name)}"
        rgba = _tint(shape.color, color, alpha=alpha)
        if shape.kind == "mesh":
            arch = rr.Mesh3D(vertex_positions=shape.vertices, triangle_indices=shape.triangles,
                             vertex_normals=shape.normals, albedo_factor=rgba)
        elif shape.kind == "box":
            arch = rr.Boxes3D(half_sizes=[shape.half_sizes], colors=[rgba], fill_mode="solid")
        elif shape.kind == "cylinder":
            arch = rr.Cylinders3D(lengths=[shape.length], radii=[shape.radius], colors=[rgba],
                                  fill_mode="solid")
        elif shape.kind == "capsule":
            arch = rr.Capsules3D(lengths=[shape.length], radii=[shape.radius], colors=[rgba],
                                 translations=[[0.0, 0.0, -0.5 * shape.length]], fill_mode="solid")
        else:  # sphere
            arch = rr.Ellipsoids3D(half_sizes=[[shape.radius] * 3], colors=[rgba], fill_mode="solid")
        rec.log(path, arch, static=True)
        log.poses(path, t, pose)


def _log_scene(log: _Logger, case: Case, s: CaseSeries, color, visual):
    """3D: robot, soles, support polygon, ZMP, CoM, CoPs and contact forces of one case."""
    rr, rec, robot = log.rr, log.rec, log.robot
    ref = case.reference
    t = s.t
    base = paths.world(s.slug)
    rec.log(base, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if visual is not None:
        _log_robot(log, base, t, color, visual, shape_poses(robot, visual, ref))
    for cname, corners in s.soles.items():
        path = f"{base}/soles/{paths.part(cname)}"
        closed = np.concatenate([corners, corners[:, :1]], axis=1)  # (N, 5, 3) world
        rec.log(path, rr.LineStrips3D.from_fields(colors=[GREY], radii=[0.002]), static=True)
        rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                         columns=rr.LineStrips3D.columns(strips=list(closed)))
    # Support polygon: one closed strip per sample, none while airborne.
    strips = [np.vstack([p, p[:1]]) for p in s.support_polygon if len(p)]
    lengths = np.array([1 if len(p) else 0 for p in s.support_polygon])
    path = f"{base}/support_polygon"
    rec.log(path, rr.LineStrips3D.from_fields(colors=[color], radii=[0.004]), static=True)
    if strips:
        rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                         columns=rr.LineStrips3D.columns(strips=strips).partition(lengths))
    ground = np.array([np.mean(p[:, 2]) if len(p) else np.nan for p in s.support_polygon])
    ground = np.where(np.isfinite(ground), ground, np.nanmin(ground) if np.any(np.isfinite(ground))
                      else 0.0)
    log.points(f"{base}/zmp", t, s.zmp, color=(220, 20, 60), radius=0.012, label="ZMP")
    log.points(f"{base}/com", t, s.com, color=(20, 20, 20), radius=0.015, label="CoM")
    log.points(f"{base}/com_ground", t, np.column_stack([s.com[:, :2], ground]), color=(90, 90, 90),
               radius=0.008, label="CoM on the ground")
    weight = max(robot.total_mass * 9.81, 1e-9)
    for cname, c in s.contacts.items():
        log.points(f"{base}/cop/{paths.part(cname)}", t, c.cop, color=color, radius=0.01,
                   label=f"CoP {cname}")
        ok = np.all(np.isfinite(c.cop), axis=1) & (c.fz > 0)
        path = f"{base}/force/{paths.part(cname)}"
        rec.log(path, rr.Arrows3D.from_fields(colors=[_lighter(color, 0.2)], radii=[0.004]),
                static=True)
        if np.any(ok):
            cols = rr.Arrows3D.columns(origins=c.cop[ok],
                                       vectors=c.force_world[ok] * (FORCE_LENGTH / weight))
            rec.send_columns(path, indexes=[rr.TimeColumn(paths.TIMELINE, duration=t)],
                             columns=cols.partition(ok.astype(int)))


def _log_series(log: _Logger, s: CaseSeries, color):
    t = s.t
    band = _lighter(color, 0.45)
    for j, joint in enumerate(s.joint_names):
        log.scalars(paths.q(s.slug, joint), t, s.q[:, j], color=color, name=s.label)
        log.scalars(paths.tau(s.slug, joint), t, s.tau[:, j], color=color, name=s.label)
        log.scalars(paths.tau_band(s.slug, joint, "low"), t, s.tau_low[:, j], color=band,
                    name=f"{s.label}: torque-speed band", width=1.0)
        log.scalars(paths.tau_band(s.slug, joint, "high"), t, s.tau_high[:, j], color=band,
                    name=f"{s.label}: torque-speed band", width=1.0)
        log.scalars(paths.power(s.slug, joint), t, s.power[:, j], color=color, name=s.label)
    for term in ENERGY_TERMS:
        log.scalars(paths.energy(s.slug, term), t, s.energy[term], color=color,
                    name=f"{s.label}: {ENERGY_LABELS[term]}")
    for cname, c in s.contacts.items():
        log.scalars(paths.contact(s.slug, cname, "fz"), t, c.fz, color=color, name=s.label)
        log.scalars(paths.contact(s.slug, cname, "ft"), t, c.ft, color=color, name=s.label)
        log.scalars(paths.contact(s.slug, cname, "cone_margin"), t, c.margin, color=color,
                    name=s.label)
    if s.contacts:
        log.scalars(paths.zmp_margin(s.slug), t, s.zmp_margin, color=color, name=s.label)
    for kind in RATIO_KINDS:
        log.scalars(paths.ratio(s.slug, kind), t, s.ratios[kind], color=color, name=s.label)


SIMULATED_TINT = 0.55  # the simulated robot and curves: the case colour, lighter by this much
SIMULATED_ALPHA = 0.6  # and the robot see-through, so the reference shows inside it
SIMULATED_3D_SAMPLES = 400  # at most this many poses of the simulated robot (plants step at 1 ms)


def _log_simulated(log: _Logger, s: CaseSeries, sim, color, visual):
    """The simulated motion of one case over its reference: robot and CoM in the case's 3D view,
    joint positions and applied torques beside the reference's in the joint panels."""
    light = _lighter(color, SIMULATED_TINT)
    name = f"{s.label}: simulated"
    root = paths.simulated_world(s.slug)
    stride = max(1, int(np.ceil(len(sim.t) / SIMULATED_3D_SAMPLES)))
    keep = np.unique(np.r_[np.arange(0, len(sim.t), stride), len(sim.t) - 1])
    if visual is not None:
        poses = shape_poses(log.robot, visual, _samples(sim, keep))
        _log_robot(log, root, sim.t[keep], light, visual, poses, alpha=SIMULATED_ALPHA)
    log.points(f"{root}/com", sim.t, sim.com, color=light, radius=0.015, label="CoM (simulated)")
    for j, joint in enumerate(sim.joint_names):
        log.scalars(paths.simulated_q(s.slug, joint), sim.t, sim.q[:, j], color=light, name=name, width=1.5)
        log.scalars(paths.simulated_tau(s.slug, joint), sim.t, sim.tau[:, j], color=light, name=name,
                    width=1.5)


def _samples(ref, keep: np.ndarray):
    """The reference at the sample indices `keep` (for drawing only)."""
    from dataclasses import fields, replace

    arrays = {f.name: getattr(ref, f.name)[keep] for f in fields(ref)
              if isinstance(getattr(ref, f.name), np.ndarray)}
    return replace(ref, wrenches={c: w[keep] for c, w in ref.wrenches.items()},
                   cop={c: p[keep] for c, p in ref.cop.items()}, **arrays)


def _simulation_markdown(cases: list[Case], series: list[CaseSeries]) -> str:
    """Text panel section: which cases carry a simulated motion and how far it strays."""
    rows = []
    for c, s in zip(cases, series):
        if c.simulated is None:
            continue
        err = np.abs(joint_tracking_error(c.reference, c.simulated))
        i, j = np.unravel_index(int(np.argmax(err)), err.shape) if err.size else (0, 0)
        rows.append([s.label, c.simulated.meta.get("source", "?"), len(c.simulated.t),
                     format_value(float(err[i, j]) if err.size else float("nan")),
                     f"{s.joint_names[j]} at {format_value(float(c.simulated.t[i]))} s" if err.size else ""])
    if not rows:
        return ""
    return ("## Simulated motions\n\nDrawn over the reference in a lighter colour (3D: see-through "
            "robot and CoM; joint angles and torques: thin lighter curves).\n\n"
            + table(["case", "source", "samples", "max joint tracking error [rad or m]", "where"], rows))


def _log_limits(log: _Logger, series: list[CaseSeries], robot):
    t0 = min(float(s.t[0]) for s in series)
    t1 = max(float(s.t[-1]) for s in series)
    ends = np.array([t0, t1])
    for j, joint in enumerate(robot.joint_names):
        for side, value in (("lower", robot.lower[j]), ("upper", robot.upper[j])):
            if np.isfinite(value) and abs(value) < 1e10:
                log.scalars(paths.q_limit(joint, side), ends, np.full(2, value), color=GREY,
                            name=f"{side} limit", width=1.0)
    log.scalars(paths.RATIO_ONE, ends, np.ones(2), color=GREY, name="limit (ratio 1)", width=1.0)


def _scene_points(cases: list[Case], series: list[CaseSeries], robot) -> np.ndarray:
    """Points the 3D camera should see: bodies at start and end, CoM, ZMP and soles."""
    pts = [s.com for s in series] + [s.zmp for s in series]
    for c, s in zip(cases, series):
        pts += [sole.reshape(-1, 3) for sole in s.soles.values()]
        pts.append(body_positions(robot, c.reference, samples=(0, len(s.t) - 1)))
        if c.simulated is not None:
            pts.append(body_positions(robot, c.simulated, samples=(0, len(c.simulated.t) - 1)))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


class Comparison:
    """Cases, their series and the blueprint, computed once for any sink."""

    def __init__(self, cases, robot, summaries=None, *, with_robot: bool = True):
        self.cases = as_cases(cases, summaries)
        self.robot = robot
        self.series = compute_all(self.cases, robot)
        self.visual = load_visual(robot) if with_robot else None
        self.blueprint = build_blueprint(self.series, robot,
                                         _scene_points(self.cases, self.series, robot),
                                         simulated=[s.slug for c, s in zip(self.cases, self.series)
                                                    if c.simulated is not None])

    @property
    def name(self) -> str:
        return " vs ".join(c.label for c in self.cases)

    def record(self, rec) -> None:
        """Log the whole comparison into an open RecordingStream (its sink already set)."""
        log = _Logger(rec, self.robot)
        rr = log.rr
        text = summary_markdown(self.series, self.robot, [c.source for c in self.cases],
                                title="motionopt dashboard",
                                sections=(_simulation_markdown(self.cases, self.series),))
        if self.visual is not None and self.visual.skipped:
            text += ("\n\nVisuals not drawn (unsupported geometry): "
                     + ", ".join(self.visual.skipped) + "\n")
        rec.log(paths.STUDY, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
        _log_limits(log, self.series, self.robot)
        for i, (case, s) in enumerate(zip(self.cases, self.series)):
            color = case_color(i)
            _log_scene(log, case, s, color, self.visual)
            _log_series(log, s, color)
            if case.simulated is not None:
                _log_simulated(log, s, case.simulated, color, self.visual)


def _new_recording(name: str):
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()))
    rec.send_recording_name(name)
    return rec


def write_dashboard(cases, robot, path, summaries=None, *, with_robot: bool = True) -> Path:
    """Write the comparison of `cases` on `robot` to a rerun `.rrd` file, atomically.

    cases: list of `Case`, of (label, Reference) pairs, or dict label -> Reference (see
    `series.as_cases`); summaries: optional dict label -> figures (or list aligned with cases)
    shown in the text panel. The file is recorded under a temporary name beside `path` and
    renamed into place once complete. Returns `path`.
    """
    path = Path(path)
    comp = Comparison(cases, robot, summaries, with_robot=with_robot)
    with atomic_path(path) as tmp:
        rec = _new_recording(comp.name)
        rec.save(tmp, default_blueprint=comp.blueprint)
        comp.record(rec)
        rec.flush()
        rec.disconnect()
    return readable(path)


# ---- live: serve or connect --------------------------------------------------------------------
def parse_address(addr: str | None, default_host: str = "127.0.0.1", default_port: int = 9876):
    """(host, port) from 'host', 'host:port', ':port', 'port' or '[v6]:port'."""
    if not addr:
        return default_host, default_port
    addr = addr.strip()
    if addr.startswith("["):
        host, _, rest = addr[1:].partition("]")
        port = rest.lstrip(":") or str(default_port)
    elif addr.count(":") == 1:
        host, port = addr.split(":")
    elif addr.isdigit():
        host, port = default_host, addr
    else:
        host, port = addr, str(default_port)
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"bad address '{addr}': port must be a number in 1..65535")
    return host or default_host, int(port)


def grpc_url(addr: str | None) -> str:
    """A rerun gRPC proxy URL from a URL, 'host:port' or a port (default 127.0.0.1:9876)."""
    if addr and "://" in addr:
        return addr
    host, port = parse_address(addr)
    host = f"[{host}]" if ":" in host else host
    return f"rerun+http://{host}:{port}/proxy"


def _wait_for_port(host: str, port: int, proc, timeout: float = 15.0) -> None:
    connect_host = "127.0.0.1" if host in ("0.0.0.0", "") else ("::1" if host == "::" else host)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise UserError(f"the rerun server exited at start (code {proc.returncode}); "
                            f"is {host}:{port} already in use?")
        try:
            with socket.create_connection((connect_host, port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.1)
    raise UserError(f"the rerun server did not listen on {host}:{port} within {timeout:.0f} s")


def rerun_cli() -> str:
    """Path of the `rerun` binary shipped with rerun-sdk (RERUN_CLI_PATH overrides it)."""
    import os
    import shutil

    if os.environ.get("RERUN_CLI_PATH"):
        return os.environ["RERUN_CLI_PATH"]
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform.startswith("win")
                                                 else "rerun")
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    found = shutil.which("rerun")
    if not found:
        raise UserError("the rerun command-line tool is not installed (pip install rerun-sdk)")
    return found


def web_viewer_url(host: str, web_port: int, grpc: str) -> str:
    """The address a browser opens: the web viewer, told which gRPC proxy to read."""
    from urllib.parse import quote

    host = f"[{host}]" if ":" in host else host
    return f"http://{host}:{web_port}/?url={quote(grpc, safe='')}"


def serve_dashboard(cases, robot, bind: str | None = None, summaries=None, *,
                    with_robot: bool = True, wait: bool = True, web_port: int | None = None):
    """Serve the comparison over gRPC on `bind` (default 127.0.0.1:9876) until interrupted;
    with `web_port`, also the rerun web viewer over HTTP on that port of the same host.

    The SDK's own `serve_grpc` (and `serve_web_viewer`) listen on every interface, so the server is
    the `rerun` CLI (`--serve-grpc`, or `--serve-web` for the web viewer too) started with an
    explicit `--bind`; this process sends the data to it and the server keeps it for viewers that
    connect later. Returns (process, url) when `wait` is False: the web viewer's URL with
    `web_port`, else the gRPC URL.
    """
    host, port = parse_address(bind)
    if web_port is not None and (not 0 < int(web_port) < 65536 or int(web_port) == port):
        raise UserError(f"web port {web_port} must be in 1..65535 and differ from the gRPC port {port}",
                        field="web_port")
    comp = Comparison(cases, robot, summaries, with_robot=with_robot)
    import signal

    if web_port is None:
        cmd = [rerun_cli(), "--serve-grpc", "--bind", host, "--port", str(port)]
    else:
        cmd = [rerun_cli(), "--serve-web", "--bind", host, "--port", str(port),
               "--web-viewer-port", str(int(web_port))]
    import os

    # rerun's start-up lines print a second URL (with "localhost"): only warnings, unless asked
    env = {**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "warn")}
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env)

    def _stop(signum, frame):  # SIGTERM ends the server like Ctrl-C does
        raise KeyboardInterrupt

    # SIGINT too: a process started in the background of a script inherits SIGINT ignored, and
    # Python then never raises KeyboardInterrupt, so "until Ctrl-C" would be forever
    stops = (signal.SIGTERM, signal.SIGINT) if wait else ()
    previous = {sig: signal.signal(sig, _stop) for sig in stops}
    try:
        _wait_for_port(host, port, proc)
        if web_port is not None:
            _wait_for_port(host, int(web_port), proc)
        connect_host = "127.0.0.1" if host == "0.0.0.0" else ("::1" if host == "::" else host)
        url = grpc_url(f"[{connect_host}]:{port}" if ":" in connect_host else f"{connect_host}:{port}")
        rec = _new_recording(comp.name)
        rec.connect_grpc(url, default_blueprint=comp.blueprint)
        comp.record(rec)
        rec.flush(timeout_sec=60.0)
        rec.disconnect()
        if web_port is not None:
            url = web_viewer_url(connect_host, int(web_port), url)
        if not wait:
            return proc, url
        if web_port is not None:
            print(f"web viewer on {host}:{web_port}, data on {host}:{port}; open in a browser: {url}  "
                  "(Ctrl-C to stop)", flush=True)
        else:
            print(f"serving on {host}:{port}; view with: rerun {url}  (Ctrl-C to stop)", flush=True)
        proc.wait()
    except BaseException:
        stop_server(proc)
        raise
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return proc, url


def stop_server(proc) -> None:
    """End a server started by `serve_dashboard` (this process's own child, by its handle)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def connect_dashboard(cases, robot, addr: str | None = None, summaries=None, *,
                      with_robot: bool = True, timeout: float = 30.0) -> str:
    """Send the comparison to a running viewer or proxy (default rerun+http://127.0.0.1:9876/proxy)."""
    from urllib.parse import urlsplit

    url = grpc_url(addr)
    parts = urlsplit(url)
    if parts.hostname:  # fail fast: the SDK would otherwise buffer and retry for a long time
        default = 443 if parts.scheme.endswith("https") else 9876
        try:
            with socket.create_connection((parts.hostname, parts.port or default), timeout=3.0):
                pass
        except OSError as exc:
            raise UserError(f"no rerun viewer or server is listening at {url} ({exc.strerror or exc}); "
                            "start one with `rerun` or use --save") from None
    comp = Comparison(cases, robot, summaries, with_robot=with_robot)
    rec = _new_recording(comp.name)
    rec.connect_grpc(url, default_blueprint=comp.blueprint)
    comp.record(rec)
    try:
        rec.flush(timeout_sec=timeout)
    except Exception as exc:  # rerun raises its own error types on a flush timeout
        raise UserError(f"could not send to the viewer at {url} ({exc})") from None
    finally:
        rec.disconnect()
    return url


# ---- read back ---------------------------------------------------------------------------------
def read_rrd(path: str | Path) -> dict[str, dict[str, tuple[np.ndarray, list]]]:
    """Entity path -> component ('Scalars:scalars', ...) -> (times [s] or empty, values per row).

    Reads the recording store of an `.rrd` with rerun's chunk reader (rerun.chunk.RrdReader);
    rows are sorted by time, static rows have no time. Used by the tests and handy to check files.
    """
    from rerun.chunk import RrdReader

    out: dict[str, dict[str, list]] = {}
    import pyarrow as pa

    for chunk in RrdReader(str(path)).stream():
        record = chunk.to_record_batch()
        times = None
        if paths.TIMELINE in record.schema.names:  # durations in ns: read as integers, not timedelta
            col = record.column(paths.TIMELINE)
            times = [None if v is None else v * 1e-9 for v in col.cast(pa.int64()).to_pylist()]
            record = record.drop_columns([paths.TIMELINE])
        batch = record.to_pydict()
        for name, values in batch.items():
            if name in (paths.TIMELINE, "rerun.controls.RowId") or name.startswith("log_"):
                continue
            rows = out.setdefault(chunk.entity_path, {}).setdefault(name, [])
            for i, v in enumerate(values):
                if v is None:
                    continue
                tv = times[i] if times is not None and times[i] is not None else float("nan")
                rows.append((tv, v))
    result = {}
    for entity, comps in out.items():
        result[entity] = {}
        for name, rows in comps.items():
            rows.sort(key=lambda r: (np.isnan(r[0]), r[0]))
            result[entity][name] = (np.array([r[0] for r in rows]), [r[1] for r in rows])
    return result
