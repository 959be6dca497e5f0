"""Write the docs' filmstrips (docs/images/<study>.png) from the committed studies.

Each study is run (or its earlier run reused) in a folder outside the repository, its points are
drawn by `dashboard.filmstrip.write_filmstrip` (one row per point, the reference motion without
the plant's ghost), the PNG is reduced to a 256-colour palette (< 300 kB), and
docs/images/manifest.json records which study file and commit made each image
(tests/test_docs.py checks both).

    python docs/images/make_images.py --runs /tmp/motionopt_images kick kick_friction mini_kick
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
MANIFEST = HERE / "manifest.json"
MAX_BYTES = 300_000


def run_study(study: str, runs: Path) -> Path:
    """The study's run folder, solved now unless every point already has its summary.json."""
    out = runs / study
    subprocess.run([sys.executable, "-m", "motionopt", "run", str(REPO / "studies" / f"{study}.yaml"),
                    "--out", str(out)], check=True)
    return out


def draw(study: str, folder: Path, image: Path) -> list[str]:
    """The filmstrip of every point of the run folder; returns the points' hashes."""
    from motionopt.dashboard.commands import default_labels
    from motionopt.dashboard.filmstrip import write_filmstrip
    from motionopt.dashboard.series import load_case
    from motionopt.model import load_robot

    points = sorted(p for p in folder.iterdir() if (p / "reference.npz").is_file())
    cases = [load_case(p) for p in points]
    cases = sorted(cases, key=lambda c: c.summary.get("index", 0))
    cases = [replace(c, label=label, simulated=None) for c, label in zip(cases, default_labels(cases))]
    write_filmstrip(cases, load_robot(cases[0].reference.robot), image)
    shrink(image)
    return [c.summary.get("hash", Path(c.source).parent.name) for c in cases]


def shrink(image: Path) -> None:
    """A 256-colour palette PNG: the renders' smooth shading costs several times more as RGB."""
    from PIL import Image

    Image.open(image).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT) \
        .save(image, optimize=True)
    size = image.stat().st_size
    if size > MAX_BYTES:
        raise SystemExit(f"{image.name}: {size} bytes, over {MAX_BYTES}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("studies", nargs="+", help="study names under studies/ (kick, kick_friction, ...)")
    p.add_argument("--runs", type=Path, required=True, help="run folders, outside the repository")
    args = p.parse_args(argv)
    if args.runs.resolve().is_relative_to(REPO):
        raise SystemExit("--runs must be outside the repository")
    commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=REPO, check=True,
                            capture_output=True, text=True).stdout.strip()
    manifest = json.loads(MANIFEST.read_text()) if MANIFEST.is_file() else {}
    for study in args.studies:
        image = HERE / f"{study}.png"
        points = draw(study, run_study(study, args.runs), image)
        manifest[image.name] = {"study": f"studies/{study}.yaml", "commit": commit, "points": points}
        print(f"{image.relative_to(REPO)}: {image.stat().st_size} bytes, {len(points)} points")
        MANIFEST.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
