"""Static comparison report: PNG plots (matplotlib, Agg, no display) and `report.md`.

The plots show the same series as the rerun dashboard (`series.py`), cases overlaid in the same
colours; `report.md` holds the cases, study parameters, the table of figures and the plots.
Figures are drawn on `matplotlib.figure.Figure` objects (no pyplot), so no global backend or
window state is touched.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..core.atomic import atomic_path, write_text_atomic
from .series import (ENERGY_LABELS, ENERGY_TERMS, RATIO_KINDS, as_cases, case_color, compute_all,
                     joint_tracking_error, joint_units, readable)
from .text import summary_markdown

LIMIT_STYLE = dict(color="0.45", linestyle="--", linewidth=1.0)
RATIO_TITLES = {"position": "position |q - mid| / half range", "speed": "speed |qd| / qd_max",
                "torque": "torque |u| / u_max", "voltage": "torque-speed |u + k qd| / u_max"}

# (file stem, title) of every plot, in report order.
PLOTS = (("energy_split", "Energy split at the end of the motion"),
         ("energy", "Cumulative energy"),
         ("limit_ratios", "Worst limit ratios over joints"),
         ("joint_angles", "Joint angles and limits"),
         ("torques", "Joint torques and torque-speed band"),
         ("torques_zoom", "Joint torques, zoomed on the motion"),
         ("joint_power", "Joint power u qd"),
         ("contacts", "Contact forces and friction-cone margin"),
         ("support", "Support polygon, ZMP and CoM (top view)"))
# plots of the cases played on the simulation plant (a `simulated.npz` beside the reference)
SIM_PLOTS = (("tracking_error", "Simulation: joint tracking error q - q_ref"),
             ("cop_margin", "Simulation: CoP distance to the sole edge"))


def _rgb(i):
    return tuple(c / 255.0 for c in case_color(i))


def _lw(i: int) -> float:
    """Line width of case i: later cases thinner, so identical curves stay visible."""
    return max(2.8 - 0.9 * i, 1.0)


def _lighter(rgb, amount=0.5):
    return tuple(c + (1 - c) * amount for c in rgb)


def _figure(n_panels: int, *, columns: int, panel=(4.2, 2.5)):
    from matplotlib.figure import Figure

    rows = max(1, math.ceil(n_panels / columns))
    # Fixed margins instead of constrained layout: half the drawing time on large grids.
    fig = Figure(figsize=(panel[0] * columns, panel[1] * rows + 1.2), dpi=100)
    axes = fig.subplots(rows, columns, squeeze=False, sharex=True).ravel()
    for ax in axes[n_panels:]:
        ax.set_visible(False)
    return fig, axes[:n_panels]


def _finish(fig, axes, title: str, handles_labels=None):
    columns = _columns_of(axes)
    n = len(axes)
    for k, ax in enumerate(axes):
        ax.grid(True, alpha=0.3)
        if k + columns >= n:  # nothing drawn below: this panel carries the time axis
            ax.set_xlabel("time [s]")
            ax.xaxis.set_tick_params(labelbottom=True)
    if handles_labels is None:
        handles, labels = axes[0].get_legend_handles_labels()
    else:
        handles, labels = handles_labels
    fig.suptitle(title, fontsize=13, fontweight="bold", y=1 - 0.12 / fig.get_figheight())
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), frameon=False,
                   bbox_to_anchor=(0.5, 0.0))
    w, h = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(left=0.75 / w, right=1 - 0.2 / w, top=1 - 0.6 / h, bottom=0.95 / h,
                        hspace=0.45, wspace=0.3)


def _columns_of(axes) -> int:
    try:
        return axes[0].get_subplotspec().get_gridspec().ncols
    except AttributeError:
        return 1


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return readable(path)


def _joint_columns(n: int) -> int:
    return 2 if n <= 4 else (3 if n <= 12 else 5)


def _plot_joints(series, robot, kind: str, title: str):
    names = series[0].joint_names
    units = joint_units(robot)
    fig, axes = _figure(len(names), columns=_joint_columns(len(names)), panel=(3.6, 2.3))
    for j, ax in enumerate(axes):
        unit = units[j]["q" if kind == "q" else ("power" if kind == "power" else "tau")]
        for i, s in enumerate(series):
            rgb = _rgb(i)
            y = {"q": s.q, "tau": s.tau, "tau_zoom": s.tau, "power": s.power}[kind][:, j]
            ax.plot(s.t, y, color=rgb, linewidth=_lw(i), label=s.label)
            if kind == "tau":
                ax.plot(s.t, s.tau_low[:, j], color=_lighter(rgb, 0.35), linewidth=0.9,
                        linestyle=":", label=f"{s.label}: torque-speed band")
                ax.plot(s.t, s.tau_high[:, j], color=_lighter(rgb, 0.35), linewidth=0.9,
                        linestyle=":")
        if kind == "q":
            for value, name in ((robot.lower[j], "joint limits"), (robot.upper[j], None)):
                if np.isfinite(value) and abs(value) < 1e10:
                    ax.axhline(value, label=name, **LIMIT_STYLE)
        if kind == "tau":
            # Show the whole allowed band: how close the torque comes to it is the point.
            for i, s in enumerate(series):
                ax.fill_between(s.t, s.tau_low[:, j], s.tau_high[:, j], color=_rgb(i), alpha=0.07,
                                linewidth=0)
            extent = max(float(np.max(np.abs(np.concatenate([s.tau_low[:, j], s.tau_high[:, j],
                                                               s.tau[:, j]]))))
                         for s in series)
            ax.set_ylim(-1.05 * extent, 1.05 * extent)
        ax.set_title(names[j], fontsize=9)
        ax.set_ylabel(f"[{unit}]", fontsize=8)
        ax.tick_params(labelsize=7)
    _finish(fig, axes, title)
    return fig


def _plot_energy(series):
    fig, axes = _figure(4, columns=2, panel=(5.0, 2.8))
    for ax, term in zip(axes, ENERGY_TERMS):
        for i, s in enumerate(series):
            ax.plot(s.t, s.energy[term], color=_rgb(i), linewidth=_lw(i), label=s.label)
        ax.set_title(f"cumulative {ENERGY_LABELS[term]}", fontsize=10)
        ax.set_ylabel("[J]")
    _finish(fig, axes, "Cumulative energy (Joule + friction + mechanical work = total)")
    return fig


def _plot_energy_split(series):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(max(5.5, 1.8 * len(series) + 3.0), 4.2), dpi=100, layout="constrained")
    ax = fig.subplots()
    x = np.arange(len(series))
    colors = {"joule": "#d62728", "friction": "#9467bd", "work": "#7f7f7f"}
    pos_base = np.zeros(len(series))
    neg_base = np.zeros(len(series))
    for term in ("joule", "friction", "work"):
        values = np.array([s.energy[term][-1] for s in series])
        base = np.where(values >= 0, pos_base, neg_base)
        ax.bar(x, values, 0.55, bottom=base, color=colors[term], label=ENERGY_LABELS[term])
        pos_base += np.where(values >= 0, values, 0.0)
        neg_base += np.where(values < 0, values, 0.0)
    totals = np.array([s.energy["total"][-1] for s in series])
    for xi, total in zip(x, totals):
        ax.annotate(f"total {total:.4g} J", (xi, max(total, pos_base[xi])),
                    textcoords="offset points", xytext=(0, 5), ha="center", fontsize=9,
                    fontweight="bold")
    ax.set_xticks(x, [s.label for s in series])
    ax.axhline(0, color="k", linewidth=0.8)
    ax.set_ylim(min(0.0, 1.15 * neg_base.min()), 1.18 * max(pos_base.max(), 1e-12))
    ax.grid(True, axis="y", alpha=0.3)
    ax.set_ylabel("energy at the end [J]\n(Joule + friction + work = total)")
    fig.suptitle("Energy split at the end of the motion", fontsize=12, fontweight="bold")
    fig.legend(loc="outside lower center", ncol=3, frameon=False)
    return fig


def _plot_ratios(series):
    fig, axes = _figure(4, columns=2, panel=(5.0, 2.6))
    for ax, kind in zip(axes, RATIO_KINDS):
        for i, s in enumerate(series):
            ax.plot(s.t, s.ratios[kind], color=_rgb(i), linewidth=_lw(i), label=s.label)
        ax.axhline(1.0, label="limit", **LIMIT_STYLE)
        ax.set_title(RATIO_TITLES[kind], fontsize=10)
        ax.set_ylabel("ratio [-]")
        ax.set_ylim(bottom=0.0, top=max(1.1, max(float(np.nanmax(s.ratios[kind])) for s in series)
                                        * 1.08))
    _finish(fig, axes, "Worst limit ratio over joints (1 = at the limit)")
    return fig


def _plot_contacts(series):
    names = sorted({c for s in series for c in s.contacts})
    n = 2 * len(names) + 1
    fig, axes = _figure(n, columns=2, panel=(5.0, 2.6))
    k = 0
    for cname in names:
        for quantity, title, unit in (("fz", "normal force fz", "N"),
                                      ("margin", "friction-cone margin mu fz - |f_t|", "N")):
            ax = axes[k]
            k += 1
            for i, s in enumerate(series):
                if cname in s.contacts:
                    ax.plot(s.t, getattr(s.contacts[cname], quantity), color=_rgb(i),
                            linewidth=_lw(i), label=s.label)
            if quantity == "margin":
                ax.axhline(0.0, label="slip (margin 0)", **LIMIT_STYLE)
            ax.set_title(f"{cname}: {title}", fontsize=10)
            ax.set_ylabel(f"[{unit}]")
    ax = axes[k]
    for i, s in enumerate(series):
        ax.plot(s.t, s.zmp_margin, color=_rgb(i), linewidth=_lw(i), label=s.label)
    ax.axhline(0.0, label="polygon border", **LIMIT_STYLE)
    ax.set_title("ZMP margin to the support polygon (negative: outside)", fontsize=10)
    ax.set_ylabel("[m]")
    handles, labels = [], []
    for a in axes:
        for h, lab in zip(*a.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    _finish(fig, axes, "Contact forces (contact frame) and balance", (handles, labels))
    return fig


def _plot_support(series, robot):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 7.0), dpi=100, layout="constrained")
    ax = fig.subplots()
    for i, s in enumerate(series):
        rgb = _rgb(i)
        for k, (cname, corners) in enumerate(s.soles.items()):
            rect = corners[0]
            loaded = cname in s.contacts
            ax.fill(rect[:, 0], rect[:, 1], color=_lighter(rgb, 0.8) if loaded else "0.93",
                    edgecolor="0.6", linewidth=0.6, zorder=0)
            if i == 0:
                ax.annotate(cname + ("" if loaded else " (no load)"), rect.mean(axis=0)[:2],
                            ha="center", va="center", fontsize=8, color="0.35")
        poly = next((p for p in s.support_polygon if len(p)), None)
        if poly is not None:
            closed = np.vstack([poly, poly[:1]])
            ax.plot(closed[:, 0], closed[:, 1], color=rgb, linewidth=_lw(i) * 0.6,
                    label=f"{s.label}: support polygon at start")
        ax.plot(s.zmp[:, 0], s.zmp[:, 1], color=rgb, linewidth=_lw(i), label=f"{s.label}: ZMP")
        ax.plot(s.com[:, 0], s.com[:, 1], color=_lighter(rgb, 0.3), linewidth=_lw(i) * 0.6,
                linestyle="--", label=f"{s.label}: CoM (ground projection)")
        ok = np.isfinite(s.zmp[:, 0])
        if np.any(ok):
            first = np.flatnonzero(ok)[0]
            ax.plot(*s.zmp[first, :2], "o", color=rgb, markersize=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("world x [m]")
    ax.set_ylabel("world y [m]")
    ax.grid(True, alpha=0.3)
    fig.suptitle("Support polygon, ZMP and CoM, top view (dot: start)", fontsize=12,
                 fontweight="bold")
    fig.legend(loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    return fig


def _plot_tracking(pairs, robot):
    """q - q_ref of each simulated case, joint by joint (series.joint_tracking_error)."""
    names = robot.joint_names
    units = joint_units(robot)
    errors = {i: joint_tracking_error(case.reference, sim) for i, (case, sim) in pairs}
    fig, axes = _figure(len(names), columns=_joint_columns(len(names)), panel=(3.6, 2.3))
    for j, ax in enumerate(axes):
        for i, (case, sim) in pairs:
            ax.plot(sim.t, errors[i][:, j], color=_rgb(i), linewidth=_lw(i), label=case.label)
        ax.axvline(pairs[0][1][0].reference.t[-1], label="end of the motion", **LIMIT_STYLE)
        ax.set_title(names[j], fontsize=9)
        ax.set_ylabel(f"[{units[j]['q']}]", fontsize=8)
        ax.tick_params(labelsize=7)
    _finish(fig, axes, "Joint tracking error on the simulation plant, q - q_ref")
    return fig


def _plot_cop_margin(pairs, robot):
    """Distance of each contact's CoP to its sole edge: plant (solid) and reference (dotted)."""
    from ..simulate.metrics import edge_margin, sole_cop

    names = [c for c in robot.contacts if any(c in case.reference.wrenches for _i, (case, _s) in pairs)]
    fig, axes = _figure(max(1, len(names)), columns=min(2, max(1, len(names))), panel=(5.0, 2.8))

    def margins(contact, wrenches):
        out = np.full(len(wrenches), np.nan)
        for k, w in enumerate(wrenches):
            cop = sole_cop(contact, w)
            if cop is not None:
                out[k] = edge_margin(contact, cop)
        return out

    for ax, cname in zip(axes, names):
        contact = robot.contacts[cname]
        for i, (case, sim) in pairs:
            ref = case.reference
            if cname in ref.wrenches:
                ax.plot(ref.t, 1e3 * margins(contact, ref.wrenches[cname]), color=_lighter(_rgb(i), 0.3),
                        linewidth=1.2, linestyle=":", label=f"{case.label}: reference")
            ax.plot(sim.t, 1e3 * margins(contact, sim.wrenches[cname]), color=_rgb(i), linewidth=_lw(i),
                    label=f"{case.label}: plant")
        ax.axhline(0.0, label="sole edge", **LIMIT_STYLE)
        ax.set_title(f"{cname}: CoP distance to the sole edge", fontsize=10)
        ax.set_ylabel("[mm]")
    _finish(fig, axes, "CoP distance to the sole edge, from the plant's contact forces")
    return fig


def _filmstrip(cases, robot, out: Path, notes):
    """filmstrip.png (the robot at a few instants, `filmstrip.write_filmstrip`), or None with the
    reason in `notes` when this machine cannot render offscreen."""
    from .filmstrip import FILE, RenderUnavailable, write_filmstrip

    try:
        return readable(write_filmstrip(cases, robot, out / FILE))
    except RenderUnavailable as exc:
        notes.append(f"no {FILE}: {exc}")
        return None


def write_report(cases, robot, out_dir, summaries=None, *, filmstrip: bool = True,
                 notes: list | None = None) -> list[Path]:
    """Write the PNG plots, the filmstrip and `report.md` comparing `cases` on `robot` into
    `out_dir`.

    cases / summaries: as for `write_dashboard`. Returns the written paths, report.md first.
    Every file is written atomically (temporary name, then rename). Why a file was not written
    (no offscreen OpenGL for the filmstrip) is appended to `notes`, one line each.
    """
    notes = [] if notes is None else notes
    cases = as_cases(cases, summaries)
    series = compute_all(cases, robot)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    builders = {
        "energy_split": lambda: _plot_energy_split(series),
        "energy": lambda: _plot_energy(series),
        "limit_ratios": lambda: _plot_ratios(series),
        "joint_angles": lambda: _plot_joints(series, robot, "q", "Joint angles and limits"),
        "torques": lambda: _plot_joints(series, robot, "tau",
                                        "Joint torques (incl. friction) and torque-speed band "
                                        "|u + k qd| <= u_max"),
        "torques_zoom": lambda: _plot_joints(series, robot, "tau_zoom",
                                             "Joint torques (incl. friction), zoomed on the motion"),
        "joint_power": lambda: _plot_joints(series, robot, "power", "Joint power u qd"),
        "contacts": lambda: _plot_contacts(series),
        "support": lambda: _plot_support(series, robot),
    }
    has_contacts = any(s.contacts for s in series)
    written = []
    plots = []
    for stem, title in PLOTS:
        if stem in ("contacts", "support") and not has_contacts:
            continue
        fig = builders[stem]()
        written.append(_save(fig, out / f"{stem}.png"))
        plots.append((stem, title))
    simulated = [(i, (case, case.simulated)) for i, case in enumerate(cases) if case.simulated is not None]
    if simulated:
        for stem, title, build in (("tracking_error", SIM_PLOTS[0][1], _plot_tracking),
                                   ("cop_margin", SIM_PLOTS[1][1], _plot_cop_margin)):
            written.append(_save(build(simulated, robot), out / f"{stem}.png"))
            plots.append((stem, title))
    strip = _filmstrip(cases, robot, out, notes) if filmstrip else None
    body = summary_markdown(series, robot, [c.source for c in cases], title="motionopt report")
    if strip is not None:
        written.insert(0, strip)
        body += ("\n## Filmstrip\n\nThe robot at the same instants of each case (soles in orange; a "
                 "simulated case's plant motion as a blue ghost).\n\n"
                 f"![Filmstrip of the motion]({strip.name})\n")
    elif filmstrip:
        body += "\n## Filmstrip\n\n" + notes[-1] + "\n"
    plot_md = "\n\n".join(f"### {title}\n\n![{title}]({stem}.png)" for stem, title in plots)
    report = readable(write_text_atomic(out / "report.md",
                                        body + "\n## Plots\n\n" + plot_md + "\n"))
    return [report] + written
