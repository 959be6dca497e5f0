"""The displayed series of one motion, computed once from a `Reference` and its `RobotModel`.

Both the rerun dashboard and the static report draw these arrays and print these figures, so the
two can never disagree. Definitions (SI units, u = `Reference.tau`, the actuator torque including
friction, k = u_max / qd_max per joint):

- torque-speed (voltage) band: |u + k qd| <= u_max, i.e. u in [-u_max - k qd, u_max - k qd];
- joint power u qd [W];
- cumulative energies [J], trapezoidal in time and summed over joints:
  Joule losses  E_J = int sum R u^2 / K_em^2 dt,
  friction losses E_f = int sum tau_friction qd dt,
  mechanical work W = int sum (u - tau_friction) qd dt (signed: negative work is given back),
  total E = E_J + E_f + W = int sum (R u^2 / K_em^2 + u qd) dt (the paper's actuator energy);
- limit ratios (1 = at the limit): position |q - mid| / half-range, speed |qd| / qd_max,
  torque |u| / u_max, voltage |u + k qd| / u_max; the worst over joints at each sample;
- friction-cone margin of a contact [N]: mu fz - |f_t| (f_t = (fx, fy) in the contact frame);
- support polygon: convex hull of the sole rectangles of the contacts that carry load (fz > 0),
  and the ZMP margin [m]: distance from the ZMP to the polygon's border, negative outside.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.errors import UserError
from ..model.robot import RobotModel
from ..motion.reference import Reference

# Contacts with a normal force below this [N] carry no load (no CoP, not in the support polygon).
FZ_LOADED = 1e-6
RATIO_KINDS = ("position", "speed", "torque", "voltage")
ENERGY_TERMS = ("joule", "friction", "work", "total")
ENERGY_LABELS = {"joule": "Joule losses", "friction": "friction losses", "work": "mechanical work",
                 "total": "total energy"}


SIMULATED_FILE = "simulated.npz"  # written by the simulate stage beside reference.npz


@dataclass(frozen=True)
class Case:
    """One motion to compare: a label, its reference, its optional summary figures and source,
    and optionally the same motion as a plant played it (`simulated`, meta source "simulation"),
    which the dashboard overlays on the reference."""

    label: str
    reference: Reference
    summary: dict = field(default_factory=dict)
    source: str | None = None
    simulated: Reference | None = None


@dataclass(frozen=True)
class Figure:
    """One summary figure: key, human label, unit ('' for ratios), value, and where it occurs."""

    key: str
    label: str
    unit: str
    value: float
    where: str = ""

    def formatted(self) -> str:
        return format_value(self.value)


@dataclass(frozen=True)
class ContactSeries:
    """Force series of one contact. fz, ft, margin: (N,) [N]; cop: (N, 3) world [m] (NaN unloaded)."""

    name: str
    mu: float
    fz: np.ndarray
    ft: np.ndarray
    margin: np.ndarray
    force_world: np.ndarray
    cop: np.ndarray
    corners: np.ndarray  # (N, 4, 3) sole rectangle corners in the world [m]


@dataclass(frozen=True)
class CaseSeries:
    """Everything a dashboard or report shows for one case. N samples, n joints, SI units.

    q, qd, tau, tau_friction, power, tau_low, tau_high, ratio_* : (N, n). lower, upper, u_max,
    qd_max: (n,). energy: term -> (N,) cumulative [J] (terms in ENERGY_TERMS). ratios: kind ->
    (N,) worst over joints; ratio_joint: kind -> (N,) index of that joint. support_polygon: N
    arrays (M_k, 3) of the polygon's vertices (counter-clockwise, world, M_k = 0 when airborne).
    soles: every robot contact (loaded or not) -> (N, 4, 3) sole rectangle corners, world [m].
    """

    label: str
    slug: str
    robot: str
    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    tau_friction: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    u_max: np.ndarray
    qd_max: np.ndarray
    tau_low: np.ndarray
    tau_high: np.ndarray
    power: np.ndarray
    energy: dict[str, np.ndarray]
    joint_ratios: dict[str, np.ndarray]
    ratios: dict[str, np.ndarray]
    ratio_joint: dict[str, np.ndarray]
    contacts: dict[str, ContactSeries]
    com: np.ndarray
    zmp: np.ndarray
    support_polygon: tuple[np.ndarray, ...]
    soles: dict[str, np.ndarray]
    zmp_margin: np.ndarray
    figures: tuple[Figure, ...]
    meta: dict
    summary: dict

    def figure(self, key: str) -> Figure:
        for f in self.figures:
            if f.key == key:
                return f
        raise KeyError(key)


def format_value(value: float) -> str:
    """The one text form of a figure (report tables, dashboard text, tests parse it back)."""
    if value is None or not np.isfinite(value):
        return "n/a"
    return f"{value:.6g}"


def slugify(label: str) -> str:
    """An entity-path and file-name safe form of a label ("friction on" -> "friction_on")."""
    slug = re.sub(r"[^0-9A-Za-z]+", "_", label).strip("_").lower()
    return slug or "case"


def unique_slugs(labels: list[str]) -> list[str]:
    out, seen = [], {}
    for label in labels:
        slug = slugify(label)
        if slug in seen:
            seen[slug] += 1
            slug = f"{slug}_{seen[slug]}"
        else:
            seen[slug] = 1
        out.append(slug)
    return out


def cumulative_trapezoid(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N,) running integral of y(t) from t[0], trapezoidal rule, starting at 0."""
    if len(t) < 2:
        return np.zeros(len(t))
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (monotone chain) of (M, 2) points, without repeating the first."""
    pts = np.unique(np.asarray(points, float), axis=0)
    if len(pts) <= 2:
        return pts
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    pts = pts[order]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def polygon_margin(polygon: np.ndarray, point: np.ndarray) -> float:
    """Distance [m] from a 2-D point to the border of a CCW convex polygon; negative outside."""
    if len(polygon) < 3 or not np.all(np.isfinite(point)):
        return float("nan")
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    rel = point[None, :] - a
    inward = (edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0]) / length
    if np.all(inward >= 0):
        return float(inward.min())
    s = np.clip(np.einsum("ij,ij->i", rel, edge) / length**2, 0.0, 1.0)
    nearest = a + s[:, None] * edge
    return -float(np.min(np.linalg.norm(point[None, :] - nearest, axis=1)))


# Sole.CORNERS (front_left, front_right, back_left, back_right) as a polygon: back_right first,
# counter-clockwise seen from +z
_COUNTER_CLOCKWISE = [3, 1, 0, 2]


def sole_corners_local(contact) -> np.ndarray:
    """(4, 3) corners of a contact's sole rectangle in its frame, counter-clockwise seen from +z."""
    return contact.sole.corners()[_COUNTER_CLOCKWISE]


def check_compatible(ref: Reference, robot: RobotModel, source: str | None = None) -> None:
    """UserError unless `ref` was computed for `robot` (same name and actuated joints)."""
    if ref.robot != robot.name:
        raise UserError(f"reference is for robot '{ref.robot}', not '{robot.name}' "
                        "(give the right robot with --robot)", source=source)
    if tuple(ref.joint_names) != tuple(robot.joint_names):
        missing = sorted(set(robot.joint_names) ^ set(ref.joint_names))
        raise UserError(f"reference joints differ from robot '{robot.name}' "
                        f"({len(ref.joint_names)} vs {robot.n_joints} joints"
                        + (f"; differing: {', '.join(missing[:5])}" if missing else "; other order")
                        + ")", source=source)
    unknown = [c for c in ref.wrenches if c not in robot.contacts]
    if unknown:
        raise UserError(f"reference has contact '{unknown[0]}' unknown to robot '{robot.name}'",
                        source=source)


def _position_ratio(q, lower, upper):
    finite = np.isfinite(lower) & np.isfinite(upper) & ((upper - lower) < 1e10) & (upper > lower)
    mid = np.where(finite, 0.5 * (upper + lower), 0.0)
    half = np.where(finite, 0.5 * (upper - lower), 1.0)
    return np.where(finite[None, :], np.abs(q - mid) / half, 0.0)


def _worst(ratio: np.ndarray):
    """Per-sample worst value and joint index of an (N, n) ratio array (NaN-safe)."""
    if ratio.shape[1] == 0:
        return np.zeros(len(ratio)), np.zeros(len(ratio), dtype=int)
    filled = np.where(np.isfinite(ratio), ratio, -np.inf)
    idx = np.argmax(filled, axis=1)
    return ratio[np.arange(len(ratio)), idx], idx


def compute_series(ref: Reference, robot: RobotModel, label: str = "", *, slug: str | None = None,
                   summary: dict | None = None) -> CaseSeries:
    """All displayed series and summary figures of one reference (pure numerics, no plotting)."""
    from .robot3d import frame_placements

    check_compatible(ref, robot)
    act = robot.actuators
    t = np.asarray(ref.t, float)
    u, qd, q = ref.tau, ref.qd, ref.q
    k = act.u_max / act.qd_max
    tau_low = -act.u_max[None, :] - k[None, :] * qd
    tau_high = act.u_max[None, :] - k[None, :] * qd
    power = u * qd
    joule_p = (act.R / act.K_em**2)[None, :] * u**2
    fric_p = ref.tau_friction * qd
    work_p = (u - ref.tau_friction) * qd
    energy = {"joule": cumulative_trapezoid(t, joule_p.sum(axis=1)),
              "friction": cumulative_trapezoid(t, fric_p.sum(axis=1)),
              "work": cumulative_trapezoid(t, work_p.sum(axis=1))}
    energy["total"] = energy["joule"] + energy["friction"] + energy["work"]

    joint_ratios = {"position": _position_ratio(q, robot.lower, robot.upper),
                    "speed": np.abs(qd) / act.qd_max[None, :],
                    "torque": np.abs(u) / act.u_max[None, :],
                    "voltage": np.abs(u + k[None, :] * qd) / act.u_max[None, :]}
    ratios, ratio_joint = {}, {}
    for kind in RATIO_KINDS:
        ratios[kind], ratio_joint[kind] = _worst(joint_ratios[kind])

    # Soles of every contact of the robot by forward kinematics; forces of the loaded ones.
    all_names = list(robot.contacts)
    placements = frame_placements(robot, ref, [robot.contacts[c].frame_id for c in all_names])
    frames = dict(zip(all_names, placements))
    soles = {c: np.einsum("nij,kj->nki", M[:, :3, :3], sole_corners_local(robot.contacts[c]))
             + M[:, None, :3, 3] for c, M in frames.items()}
    contacts = {}
    for cname, w in ref.wrenches.items():
        contact = robot.contacts[cname]
        M = frames[cname]
        fz = w[:, 2]
        ft = np.hypot(w[:, 0], w[:, 1])
        cop = ref.cop.get(cname, np.full((len(t), 3), np.nan))
        contacts[cname] = ContactSeries(
            name=cname, mu=contact.mu, fz=fz, ft=ft, margin=contact.mu * fz - ft,
            force_world=np.einsum("nij,nj->ni", M[:, :3, :3], w[:, :3]), cop=cop,
            corners=soles[cname])

    polygons, zmp_margin = [], np.full(len(t), np.nan)
    for i in range(len(t)):
        loaded = [c for c in contacts.values() if c.fz[i] > FZ_LOADED]
        if not loaded:
            polygons.append(np.zeros((0, 3)))
            continue
        pts = np.concatenate([c.corners[i] for c in loaded])
        hull = convex_hull_2d(pts[:, :2])
        height = float(np.mean(pts[:, 2]))
        polygons.append(np.column_stack([hull, np.full(len(hull), height)]))
        zmp_margin[i] = polygon_margin(hull, ref.zmp[i, :2])

    series = CaseSeries(
        label=label or ref.robot, slug=slug or slugify(label or ref.robot), robot=ref.robot,
        joint_names=tuple(ref.joint_names), t=t, q=q, qd=qd, tau=u, tau_friction=ref.tau_friction,
        lower=robot.lower, upper=robot.upper, u_max=act.u_max, qd_max=act.qd_max,
        tau_low=tau_low, tau_high=tau_high, power=power, energy=energy, joint_ratios=joint_ratios,
        ratios=ratios, ratio_joint=ratio_joint, contacts=contacts, com=ref.com, zmp=ref.zmp,
        support_polygon=tuple(polygons), soles=soles, zmp_margin=zmp_margin, figures=(), meta=dict(ref.meta),
        summary=dict(summary or {}))
    return _with_figures(series)


def _argmax_where(arr: np.ndarray, names) -> tuple[float, str]:
    """Largest finite entry of an (N, n) array and 'name at t' text."""
    if arr.size == 0 or not np.any(np.isfinite(arr)):
        return float("nan"), ""
    flat = np.nanargmax(np.where(np.isfinite(arr), arr, -np.inf))
    i, j = np.unravel_index(flat, arr.shape)
    return float(arr[i, j]), str(names[j]) if names is not None else str(i)


def _with_figures(s: CaseSeries) -> CaseSeries:
    from dataclasses import replace

    figs = [Figure("duration", "duration", "s", float(s.t[-1] - s.t[0]) if len(s.t) else 0.0),
            Figure("samples", "samples", "", float(len(s.t)))]
    for term in ENERGY_TERMS:
        figs.append(Figure(f"energy_{term}", ENERGY_LABELS[term], "J",
                           float(s.energy[term][-1]) if len(s.t) else 0.0))
    value, where = _argmax_where(np.abs(s.power), s.joint_names)
    figs.append(Figure("peak_joint_power", "peak joint power |u qd|", "W", value, where))
    worst = ("", float("-inf"), "")
    for kind in RATIO_KINDS:
        value, where = _argmax_where(s.joint_ratios[kind], s.joint_names)
        label = {"position": "worst position ratio", "speed": "peak speed ratio",
                 "torque": "peak torque ratio", "voltage": "peak torque-speed (voltage) ratio"}[kind]
        figs.append(Figure(f"peak_{kind}_ratio", label, "", value, where))
        if np.isfinite(value) and value > worst[1]:
            worst = (kind, value, where)
    figs.append(Figure("worst_limit_ratio", "worst limit ratio", "",
                       worst[1] if worst[0] else float("nan"),
                       f"{worst[0]} of {worst[2]}" if worst[0] else ""))
    if s.contacts:
        best = (float("inf"), "")
        for c in s.contacts.values():
            loaded = c.fz > FZ_LOADED
            if np.any(loaded):
                m = float(np.min(c.margin[loaded]))
                if m < best[0]:
                    best = (m, c.name)
        figs.append(Figure("min_cone_margin", "min friction-cone margin mu fz - |f_t|", "N",
                           best[0] if best[1] else float("nan"), best[1]))
        finite = np.isfinite(s.zmp_margin)
        figs.append(Figure("min_zmp_margin", "min ZMP margin to support polygon", "m",
                           float(np.min(s.zmp_margin[finite])) if np.any(finite) else float("nan")))
    return replace(s, figures=tuple(figs))


# ---- inputs --------------------------------------------------------------------------------
def load_case(path: str | Path, label: str | None = None) -> Case:
    """A case from a run folder (reference.npz + optional summary.json) or a reference .npz file."""
    path = Path(path)
    if path.is_dir():
        npz = path / "reference.npz"
        if not npz.is_file():
            raise UserError("run folder has no reference.npz (run the post stage first)",
                            source=str(path))
        folder = path
    elif path.suffix == ".npz" or path.is_file():
        npz, folder = path, path.parent
    else:
        raise UserError("no such run folder or reference file", source=str(path))
    ref = Reference.load(npz)
    summary = {}
    sfile = folder / "summary.json"
    if sfile.is_file():
        try:
            summary = json.loads(sfile.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise UserError(f"cannot read summary ({exc})", source=str(sfile)) from None
        from ..motion.summary import summary_problem

        problem = summary_problem(summary, in_store=False)
        if problem:  # wrong field types would fail somewhere in the panels instead
            raise UserError(f"corrupt: {problem}", source=str(sfile))
    if label is None:
        label = folder.name if npz.name == "reference.npz" else npz.stem
    simulated = None
    sim_file = folder / SIMULATED_FILE
    if npz.name == "reference.npz" and sim_file.is_file():
        simulated = Reference.load(sim_file)
        if (simulated.robot, tuple(simulated.joint_names)) != (ref.robot, tuple(ref.joint_names)):
            raise UserError(f"the simulated motion is not of the reference's robot '{ref.robot}' and "
                            "joints", source=str(sim_file))
    return Case(label=label, reference=ref, summary=summary, source=str(npz), simulated=simulated)


def as_cases(cases, summaries=None) -> list[Case]:
    """Normalise the accepted case forms to a list of `Case`.

    `cases`: a list of `Case`, of (label, Reference) pairs, of bare References (labelled from
    meta friction on/off), or a dict label -> Reference. `summaries`: a dict label -> dict or a
    list aligned with the cases; it overrides each case's own summary.
    """
    if isinstance(cases, dict):
        cases = list(cases.items())
    if isinstance(cases, (Case, Reference)):
        cases = [cases]
    out = []
    for i, item in enumerate(cases):
        if isinstance(item, Case):
            out.append(item)
        elif isinstance(item, Reference):
            fr = item.meta.get("friction")
            label = f"friction {'on' if fr else 'off'}" if isinstance(fr, bool) else f"case {i + 1}"
            out.append(Case(label=label, reference=item))
        elif isinstance(item, (tuple, list)) and len(item) == 2 and isinstance(item[1], Reference):
            out.append(Case(label=str(item[0]), reference=item[1]))
        else:
            raise TypeError(f"case {i}: expected Case, (label, Reference) or Reference, "
                            f"got {type(item).__name__}")
    if not out:
        raise UserError("nothing to compare: no case given")
    if summaries is not None:
        from dataclasses import replace

        if isinstance(summaries, dict):
            out = [replace(c, summary=dict(summaries.get(c.label, c.summary) or {})) for c in out]
        else:
            summaries = list(summaries)
            if len(summaries) != len(out):
                raise ValueError(f"{len(summaries)} summaries for {len(out)} cases")
            out = [replace(c, summary=dict(s or {})) for c, s in zip(out, summaries)]
    return out


def joint_tracking_error(reference: Reference, simulated: Reference) -> np.ndarray:
    """(N_sim, n) simulated minus reference joint positions at the simulated samples [rad or m]
    (the reference linearly interpolated; held before its first and after its last sample)."""
    q_ref = np.column_stack([np.interp(simulated.t, reference.t, reference.q[:, j])
                             for j in range(len(reference.joint_names))])
    return simulated.q - q_ref


def compute_all(cases, robot: RobotModel, summaries=None) -> list[CaseSeries]:
    """Series of every case, with unique slugs, after checking each fits `robot`."""
    cases = as_cases(cases, summaries)
    for c in cases:
        check_compatible(c.reference, robot, source=c.source)
    slugs = unique_slugs([c.label for c in cases])
    return [compute_series(c.reference, robot, c.label, slug=s, summary=c.summary)
            for c, s in zip(cases, slugs)]


def readable(path: Path) -> Path:
    """Give a written file the usual permissions (the atomic writer's temp files are 0600)."""
    import os

    umask = 0o022  # read, not set: os.umask() would change it for every thread meanwhile
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                umask = int(line.split()[1], 8)
    except OSError:
        pass
    os.chmod(path, 0o666 & ~umask)
    return path


def joint_units(robot: RobotModel) -> list[dict[str, str]]:
    """Units of each actuated joint: q, qd, tau (rad, rad/s, N m or m, m/s, N for prismatic)."""
    units = robot.joint_units
    return [{"q": "m", "qd": "m/s", "tau": "N", "power": "W"} if units[name] == "m"
            else {"q": "rad", "qd": "rad/s", "tau": "N m", "power": "W"} for name in robot.joint_names]


# Case colours (RGB 0-255), shared by the dashboard and the report so a case looks the same in both.
CASE_COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
               (140, 86, 75), (227, 119, 194), (23, 190, 207))


COLOR_NAMES = ("blue", "orange", "green", "red", "purple", "brown", "pink", "cyan")


def case_color(index: int) -> tuple[int, int, int]:
    return CASE_COLORS[index % len(CASE_COLORS)]


def case_color_name(index: int) -> str:
    return COLOR_NAMES[index % len(COLOR_NAMES)]
