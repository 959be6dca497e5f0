"""Results you can find: reports and dashboards outside the result store by default, cases
labelled by what they changed, report folders not taken for results, post verdicts in `status`
and `compare`, and .npz errors that never advise numpy's `allow_pickle`."""

import glob
import json
import pickle

import numpy as np
import pytest

from motionopt.cli import main
from motionopt.dashboard.examples import friction_comparison
from motionopt.core.errors import UserError


@pytest.fixture(scope="module")
def store(mini_biped, tmp_path_factory):
    """A result store of two points of study 'swing' (friction on / off), as `motionopt run` lays it out."""
    root = tmp_path_factory.mktemp("nav") / "runs" / "swing"
    cases = friction_comparison(mini_biped, support="left_foot", samples=21, posture="crouch")
    for k, (digest, case) in enumerate(zip(("a1a1a1a1a1a1", "b2b2b2b2b2b2"), cases)):
        folder = root / digest
        folder.mkdir(parents=True)
        case.reference.save(folder / "reference.npz")
        summary = {"hash": digest, "status": "converged", "study": "swing", "index": k,
                   "overrides": {"friction.enabled": k == 0}, "criterion": 1.0 + k,
                   "post_ok": k == 0, "post_failure": None if k == 0 else
                   "transition_from_rest: torque ratio 1.3 on left_knee at 0.12 s"}
        (folder / "summary.json").write_text(json.dumps(summary))
    (root / "study.json").write_text(json.dumps({
        "study": "swing", "points": [{"hash": "a1a1a1a1a1a1", "index": 0, "overrides": {"friction.enabled": True}},
                                     {"hash": "b2b2b2b2b2b2", "index": 1, "overrides": {"friction.enabled": False}}]}))
    return root


def test_dashboard_defaults_outside_the_store_and_labels_by_swept_values(store, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["dashboard", *sorted(glob.glob(f"{store}/*/")), "--no-robot-3d"])
    assert code == 0
    out = tmp_path / "reports" / "swing.rrd"
    assert out.is_file() and not list(store.glob("*.rrd"))
    assert capsys.readouterr().out.startswith("wrote reports/swing.rrd (2 cases)")
    from motionopt.dashboard.rerun_dashboard import read_rrd

    content = read_rrd(out)
    assert any(p.startswith("/cases/friction_enabled_true/q/") for p in content)
    assert any(p.startswith("/cases/friction_enabled_false/q/") for p in content)
    assert not any("a1a1a1a1a1a1" in p for p in content)


def test_labels_fall_back_to_study_name_then_folder_and_stay_distinct():
    from motionopt.dashboard.commands import default_labels, default_name
    from motionopt.dashboard.series import Case

    def case(label, summary):
        return Case(label=label, reference=None, summary=summary, source="")

    kick = case("4487289ef5a0", {"study": "kick", "overrides": {}})
    swept = case("b0ee3710a04a", {"study": "kick_friction", "overrides": {"friction.enabled": False}})
    bare = case("swing_on", {})
    assert default_labels([kick, swept, bare]) == ["kick", "kick_friction: friction.enabled=false", "swing_on"]
    assert default_labels([swept]) == ["friction.enabled=false"]
    assert default_name([kick, swept]) == "comparison" and default_name([kick]) == "kick"


def test_report_defaults_outside_the_store_and_a_report_folder_is_skipped(store, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    # the old README wrote the report into the store; the same glob then matched it
    inside = store / "report"
    assert main(["report", *sorted(glob.glob(f"{store}/*/")), "--out", str(inside)]) == 0
    capsys.readouterr()
    assert main(["report", *sorted(glob.glob(f"{store}/*/"))]) == 0
    captured = capsys.readouterr()
    assert f"skipping {inside}/: a report folder, not a result" in captured.err
    md = (tmp_path / "reports" / "swing" / "report.md").read_text()
    assert "friction.enabled=true" in md and "friction.enabled=false" in md


def test_status_and_compare_show_post_verdicts(store, capsys):
    assert main(["status", str(store)]) == 0
    out = capsys.readouterr().out
    assert "post-processing: 1 ok, 1 failed" in out
    assert ("b2b2b2b2b2b2 (friction.enabled=false): post FAILED: transition_from_rest: torque ratio "
            "1.3 on left_knee at 0.12 s") in out
    assert main(["compare", str(store), "--columns", "hash,post_ok,post_failure"]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert rows[0].split() == ["hash", "post_ok", "post_failure"]
    assert rows[1].split()[:2] == ["a1a1a1a1a1a1", "true"]
    assert rows[2].split()[:3] == ["b2b2b2b2b2b2", "false", "transition_from_rest:"]
    assert main(["compare", str(store)]) == 0
    assert capsys.readouterr().out.splitlines()[0].split()[-1] == "post_ok"  # a default column


@pytest.mark.parametrize("kind", ["pickle", "object array", "npy"])
def test_npz_errors_do_not_advise_allow_pickle(tmp_path, kind):
    from motionopt.motion.reference import Reference
    from motionopt.motion.solution import Solution

    path = tmp_path / "reference.npz"
    if kind == "pickle":
        path.write_bytes(pickle.dumps({"t": [0.0]}))
    elif kind == "object array":
        np.savez(path, header=np.array([{"robot": "x"}], dtype=object))
    else:
        with open(path, "wb") as fh:
            np.save(fh, np.zeros(3))
    for loader, what in ((Reference.load, "reference"), (Solution.load, "solution")):
        with pytest.raises(UserError) as err:
            loader(path)
        message = str(err.value)
        assert message.startswith(f"{path}: not a motionopt {what} file (")
        assert "allow_pickle" not in message and "pickle.load" not in message
        assert len(message.splitlines()) == 1
