"""Markdown text shared by the dashboard's text panel and the static report's `report.md`.

Numbers are written with `series.format_value` only, so tests can parse them back and compare
them with the series.
"""

from __future__ import annotations

import json

from .series import CaseSeries, case_color_name, format_value

DEFINITIONS = """\
- u is the actuator torque including friction; k = u_max / qd_max.
- torque-speed (voltage) band: |u + k qd| <= u_max; its ratio is |u + k qd| / u_max.
- Joule losses: integral of sum R u^2 / K_em^2; friction losses: integral of sum tau_friction qd;
  mechanical work: integral of sum (u - tau_friction) qd (signed); total = sum of the three.
- three totals of one run, three quadratures of the same integral: the figures here integrate the
  reference's samples (trapezoid at post.rate); summary.json's `criterion` is the optimizer's own
  sum over the integration points (what IPOPT minimised) and its `energy_signed` the dense check's
  (Pinocchio, dense_factor x the constraint points). They differ by the quadrature only (0.1% on
  the Talos kick); compare runs with one of them, not across them.
- limit ratios: 1 means at the limit (position: |q - mid| / half range, speed |qd| / qd_max,
  torque |u| / u_max); the worst limit ratio is the largest of the four.
- friction-cone margin: mu fz - |f_t| in the contact frame (negative: the contact slips).
- ZMP margin: distance from the ZMP to the border of the support polygon (negative: outside).
"""


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |",
             "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def figures_table(series: list[CaseSeries]) -> str:
    """One row per figure, one column per case: `value` or `value (where)`."""
    header = ["figure", "unit"] + [s.label for s in series]
    rows = []
    for i, fig in enumerate(series[0].figures):
        row = [fig.label, fig.unit or "-"]
        for s in series:
            f = s.figure(fig.key) if fig.key in {g.key for g in s.figures} else None
            if f is None:
                row.append("n/a")
            else:
                row.append(f.formatted() + (f" ({f.where})" if f.where else ""))
        rows.append(row)
    return table(header, rows)


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in d.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        elif isinstance(value, (list, tuple)):
            text = json.dumps(value)
            out[name] = text if len(text) <= 60 else f"[{len(value)} items]"
        elif isinstance(value, float):
            out[name] = format_value(value)
        else:
            out[name] = value
    return out


def key_value_table(title: str, dicts: list[dict], labels: list[str]) -> str:
    """A table of the union of the keys of several (flattened) dicts, one column per case."""
    flat = [_flatten(d) for d in dicts]
    keys = []
    for f in flat:
        keys += [k for k in f if k not in keys]
    if not keys:
        return ""
    rows = [[k] + [f.get(k, "") for f in flat] for k in keys]
    return table([title] + labels, rows)


def cases_table(series: list[CaseSeries], sources: list[str | None]) -> str:
    rows = [[s.label, case_color_name(i), s.slug, src or "(in memory)",
             format_value(s.t[-1] - s.t[0]), len(s.t)]
            for i, (s, src) in enumerate(zip(series, sources))]
    return table(["case", "colour", "entity / file name", "source", "duration [s]", "samples"],
                 rows)


def summary_markdown(series: list[CaseSeries], robot, sources: list[str | None],
                     title: str = "motionopt comparison", sections: tuple[str, ...] = ()) -> str:
    """The whole study text: cases, study parameters (meta), figures, summary.json, then any
    further markdown `sections`, then the definitions."""
    labels = [s.label for s in series]
    parts = [f"# {title}: {robot.name}",
             f"Robot **{robot.name}**: {robot.n_joints} actuated joints, "
             f"{'free-flyer' if robot.floating_base else 'fixed'} base, "
             f"{robot.total_mass:.4g} kg; {len(series)} case(s): "
             + ", ".join(f"**{s.label}**" for s in series) + ".",
             "## Cases", cases_table(series, sources)]
    meta = key_value_table("study parameter", [s.meta for s in series], labels)
    if meta:
        parts += ["## Study parameters", meta]
    parts += ["## Figures", figures_table(series)]
    summ = key_value_table("summary.json", [s.summary for s in series], labels)
    if summ:
        parts += ["## Run summaries", summ]
    parts += [section.strip() for section in sections if section.strip()]
    parts += ["## Definitions", DEFINITIONS]
    return "\n\n".join(parts) + "\n"
