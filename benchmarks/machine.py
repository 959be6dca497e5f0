"""Machine facts every benchmark prints before its figures (the machine is shared: quote them)."""

from __future__ import annotations

import os
import platform
import shutil
import subprocess


def machine_facts(*packages: str, compiler: bool = False) -> str:
    """nproc, CPU model, Python and the versions of `packages` (and the C compiler's first line)."""
    import importlib

    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    parts = [f"nproc {os.cpu_count()}", f"CPU {cpu}", f"Python {platform.python_version()}"]
    parts += [f"{name} {importlib.import_module(name).__version__}" for name in packages]
    if compiler:
        cc = shutil.which("cc")
        out = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout if cc else ""
        parts.append(out.splitlines()[0] if out else "no cc")
    return ", ".join(parts)
