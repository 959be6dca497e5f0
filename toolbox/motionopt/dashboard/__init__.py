"""Dashboards and static reports that compare motions (typically friction on vs friction off).

Every displayed number comes from `series.compute_series(reference, robot)`, one place for both the
rerun dashboard (`write_dashboard`) and the static report (`write_report`), so the `.rrd`, the PNGs
and `report.md` can never disagree. rerun and matplotlib are imported only inside the writers.
"""

from __future__ import annotations

from .series import Case, CaseSeries, Figure, compute_series, load_case

__all__ = ["Case", "CaseSeries", "Figure", "compute_series", "load_case", "write_dashboard",
           "write_report"]


def write_dashboard(cases, robot, path, summaries=None, **options):
    """Write a rerun `.rrd` comparing `cases` (see `rerun_dashboard.write_dashboard`)."""
    from .rerun_dashboard import write_dashboard as _write

    return _write(cases, robot, path, summaries=summaries, **options)


def write_report(cases, robot, out_dir, summaries=None, **options):
    """Write PNG plots, the filmstrip and `report.md` comparing `cases` (see `report.write_report`)."""
    from .report import write_report as _write

    return _write(cases, robot, out_dir, summaries=summaries, **options)
