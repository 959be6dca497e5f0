"""Reading an `.rrd` file back (the tests, and checking files by hand)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import paths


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
