"""The export stage of a point run: reference.npz -> the study's formats in the point's export/
folder, and the summary's `exports` (or `exports_error`)."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import StorageError, UserError
from ..core.sections import section


def export_stage(exports, name: str, ref, out_dir: Path, summary: dict, progress) -> None:
    """`exports` (the schema's `Exports` section): its formats into out_dir/export, files named
    after the study `name` (a UserError becomes `exports_error`)."""
    from ..core.phases import announce

    formats = list(section(exports, "exports").formats)
    try:
        from . import export_reference

        paths = export_reference(ref, out_dir / "export", formats, name=name)
        summary["exports"] = [str(p.relative_to(out_dir)) for p in paths]
    except StorageError:
        raise  # a full disk: the point stays unfinished
    except UserError as exc:
        summary["exports_error"] = str(exc)
        announce(progress, "export", f"failed: {exc}")
