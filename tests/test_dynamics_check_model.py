"""`motionopt check-model`: the README's main job, as a user runs it."""

import json

from motionopt import cli
from motionopt.dynamics import check

FLOATING_KEYS = {"nv", "samples", "max_rnea", "max_rnea_fext", "max_drnea_dq", "max_drnea_dv",
                 "max_drnea_da", "max_frame_placement", "max_frame_velocity",
                 "max_frame_acceleration", "max_com", "max_jacobian_transpose", "max_support_base",
                 "max_support_wrench"}


def test_check_model_talos_json(capsys):
    code = cli.main(["check-model", "models/talos", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(out) == FLOATING_KEYS
    assert out["nv"] == 36 and out["samples"] == 20
    assert max(v for k, v in out.items() if k.startswith("max_")) <= 1e-12  # ~1e-15 observed


def test_check_model_fixed_base_has_no_support_rows(capsys):
    code = cli.main(["check-model", "rotor", "--json", "--samples", "3", "--seed", "7"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["samples"] == 3 and out["nv"] == 1
    assert set(out) == FLOATING_KEYS - {"max_support_base", "max_support_wrench"}


def test_check_model_table_and_failure_exit(capsys, monkeypatch):
    assert cli.main(["check-model", "mini_biped", "--samples", "2"]) == 0
    text = capsys.readouterr().out
    assert "support_base" in text and "FAIL" not in text
    monkeypatch.setattr(check, "TOLERANCE", -1.0)  # every error now counts as too large
    assert cli.main(["check-model", "mini_biped", "--samples", "2"]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_check_model_user_errors(capsys):
    assert cli.main(["check-model", "models/no_such_robot"]) == 2
    assert "unknown robot" in capsys.readouterr().err
