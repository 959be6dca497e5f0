"""Every stage has the same shape (issue 20, "every stage of the same shape") and is handed the
schema's frozen sections (issue 20, "read once, pass typed"): each stage folder has `stage.py`,
`options.py` and a README (and `commands.py` where it has a CLI); each stage entry point refuses
a plain mapping; `pipeline.py` and the stages' entry modules re-fill no default with
`.get(key, default)` on a config section (the AST check below, shown failing on the old code)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "toolbox" / "motionopt"
STAGES = ("optimize", "verify", "post", "export", "simulate", "dashboard")
WITH_CLI = ("optimize", "post", "export", "simulate", "dashboard")
ENTRY_MODULES = [PKG / "pipeline.py", *(PKG / s / "stage.py" for s in STAGES)]
# what a config section is called where it is read; `summary` and report dicts are data, not config
SECTION_NAMES = {"config", "cfg", "section", "solver", "post", "post_cfg", "exports", "simulate",
                 "sim_cfg", "motion", "friction", "disc", "discretization", "dashboard", "refine"}


@pytest.mark.parametrize("stage", STAGES)
def test_each_stage_folder_has_the_same_shape(stage):
    folder = PKG / stage
    expected = ["stage.py", "options.py", "README.md"] + (["commands.py"] if stage in WITH_CLI else [])
    missing = [name for name in expected if not (folder / name).is_file()]
    assert not missing, f"{stage}/ lacks {missing}"
    assert "stage.py" in (folder / "README.md").read_text(encoding="utf-8")


def section_defaults(source: str, filename: str = "<source>") -> list[str]:
    """`file:line: call` of every `.get(` on a config section, and every `.get(key, default)`."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr == "get"):
            continue
        receiver = node.func.value
        name = receiver.id if isinstance(receiver, ast.Name) else (
            receiver.attr if isinstance(receiver, ast.Attribute) else "")
        if len(node.args) > 1 or name in SECTION_NAMES or (
                isinstance(receiver, ast.Call) and isinstance(receiver.func, ast.Attribute)
                and receiver.func.attr == "get"):  # config.get("post").get(...)
            found.append(f"{filename}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_the_check_finds_a_refilled_default():
    """The check can fail: the pipeline as it read its sections before (issue 20)."""
    old = ('post_cfg = config.get("post") or {}\n'
           'rate = float(post_cfg.get("rate", 200.0))\n'
           'formats = list((config.get("exports") or {}).get("formats") or [])\n'
           'summary.get("post_error")\n')
    assert len(section_defaults(old)) == 3


def test_pipeline_and_stage_entry_points_read_sections_by_attribute():
    found = [hit for path in ENTRY_MODULES
             for hit in section_defaults(path.read_text(encoding="utf-8"), str(path.relative_to(PKG)))]
    assert not found, "defaults re-filled from a config mapping:\n" + "\n".join(found)


def _point_sections():
    from motionopt.study.point import point_config
    from optim_cases import study_config

    return point_config(study_config("mini_kick"))


@pytest.mark.parametrize("stage", ["post", "export", "simulate", "optimize", "dashboard"])
def test_a_stage_given_a_mapping_is_refused(stage, tmp_path):
    study = _point_sections()
    as_dict = {name: getattr(study, name).model_dump() for name in ("post", "exports", "simulate",
                                                                    "solver", "dashboard", "motion")}
    with pytest.raises(TypeError, match="schema's model"):
        if stage == "post":
            from motionopt.post.stage import post_stage

            post_stage(None, as_dict["post"], None, tmp_path, {}, motion=study.motion, robot_source="x")
        elif stage == "export":
            from motionopt.export.stage import export_stage

            export_stage(as_dict["exports"], "x", None, tmp_path, {}, None)
        elif stage == "simulate":
            from motionopt.simulate.stage import simulate_stage

            simulate_stage(as_dict["simulate"], tmp_path, {}, None)
        elif stage == "optimize":
            from motionopt.optimize.stage import optimize_stage

            optimize_stage(None, as_dict["solver"], tmp_path)
        else:
            from motionopt.dashboard.stage import dashboard_stage

            dashboard_stage(tmp_path, [], None, {**as_dict["dashboard"], "enabled": True})


def test_the_dense_check_takes_its_options_record():
    from motionopt.verify.stage import verify_stage

    with pytest.raises(TypeError, match="DenseCheck"):
        verify_stage(None, None, [0.0, 1.0], {"factor": 10, "tolerance": 0.01}, phases=None)


def test_a_saved_config_the_schema_refuses_is_one_line(tmp_path):
    """A config.yaml edited by hand is refused where it is read, naming the field."""
    import yaml

    from motionopt.core.errors import UserError
    from motionopt.study.point import saved_point_config
    from optim_cases import study_config

    config = study_config("mini_kick")
    config["simulate"]["plant_step"] = 0.01  # not a whole number of plant steps per control period
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config), encoding="utf-8")
    with pytest.raises(UserError, match="config.yaml"):
        saved_point_config(tmp_path)
    assert saved_point_config(tmp_path / "none") is None
