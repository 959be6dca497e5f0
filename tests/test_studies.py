"""Every study in studies/ loads, and its first point builds into an NLP (without solving)."""

import copy
from pathlib import Path

import numpy as np
import pytest

from motionopt.optimize.posture import posture_study
from motionopt.problem.build import build_problem
from motionopt.optimize.nlp import Transcription
from motionopt.study.loader import load_study

STUDIES = sorted((Path(__file__).resolve().parents[1] / "studies").glob("*.yaml"))


def _unsolved(config: dict) -> dict:
    """Solved postures replaced by their `from` posture (building needs no solve)."""
    config = copy.deepcopy(config)
    for key in ("initial_posture", "final_posture"):
        name = config["motion"].get(key)
        if isinstance(name, str) and name in (config.get("postures") or {}):
            config["motion"][key] = config["postures"][name]["from"]
    return config


def test_there_are_showcase_studies():
    names = {p.stem for p in STUDIES}
    assert {"kick", "throw", "lift", "kick_friction", "friction_sweep", "lift_mass_sweep"} <= names


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_study_loads_and_builds(path):
    study = load_study(path)
    assert study.points
    config = study.points[0].resolved()
    for name in config.get("postures") or {}:
        problem = build_problem(posture_study(config, name))
        assert problem.layout.n_coef == 4
    problem = build_problem(_unsolved(config))
    tr = Transcription(problem, np.linspace(0, 1, int(config["discretization"]["constraint_points"])))
    assert tr.g.numel() == len(tr.lbg) == len(tr.ubg)
    assert tr.layout.n_x > 0
    names = {b.name for b in problem.terms.blocks} | {c.name for c in problem.terms.coefficient_bounds}
    for spec in config.get("constraints") or []:
        # every term gives rows, or says in a note why it has nothing to constrain here (no
        # collision shapes, no swinging contact)
        assert any(n == spec["name"] or n.startswith(spec["name"] + ":") for n in names) or \
            any(note.startswith(spec["name"] + ":") for note in problem.terms.notes), spec["name"]
