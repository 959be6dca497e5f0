"""Record a comparison of motions to rerun: a `.rrd` file (`write_dashboard`, here), a served
stream or a running viewer (`serve_dashboard`, `connect_dashboard`: `live.py`); `read_rrd`
(`rrd.py`) reads a file back.

The comparison (cases, series, blueprint) is `comparison.py`, what it logs `recording.py`, entity
paths `paths.py`, the layout `blueprint.py`.
"""

from __future__ import annotations

from pathlib import Path

from ..core.atomic import atomic_path
from .comparison import Comparison, new_recording
from .live import (connect_dashboard, grpc_url, parse_address, rerun_cli, serve_dashboard, stop_server,
                   web_viewer_url)
from .recording import SIMULATED_3D_SAMPLES
from .rrd import read_rrd
from .series import readable

__all__ = ["Comparison", "SIMULATED_3D_SAMPLES", "connect_dashboard", "grpc_url", "parse_address",
           "read_rrd", "rerun_cli", "serve_dashboard", "stop_server", "web_viewer_url", "write_dashboard"]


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
        rec = new_recording(comp.name)
        rec.save(tmp, default_blueprint=comp.blueprint)
        comp.record(rec)
        rec.flush()
        rec.disconnect()
    return readable(path)
