"""The hostile-input corpus: malformed studies and robot files, each with the command run on it,
its exit code and the first line it must print on stderr (no tests here; test_hostile_inputs.py
runs them).

A case is a set of files written to a fresh folder (`{d}` in a command or an expected line is that
folder), a `motionopt` command run there, the exit code, and a prefix of the first stderr line.
`isolated` cases (alias bombs, devices, huge inputs: what could hang or eat memory if a limit were
missing) run in a subprocess with a memory and time budget; the others in-process.

Line numbers: BASE's lines are 1 name, 2 robot, 3 motion, 4 duration, 5 contacts,
6 initial_posture, 7 criteria, 8 the energy criterion; anything appended starts at line 9. ROBOT is
models/mini_biped/robot.yaml, whose lines the robot cases name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from test_study_errors import BASE  # the minimal study of the located-error tests (lines above)

REPO = Path(__file__).resolve().parents[1]
MINI = REPO / "models" / "mini_biped"
ROBOT = (MINI / "robot.yaml").read_text(encoding="utf-8")


V = "motionopt validate: error: "
CM = "motionopt check-model: error: "


@dataclass(frozen=True)
class Copy:
    """A file copied from the repository (the robot's URDF)."""

    source: Path


@dataclass(frozen=True)
class Special:
    """A path that is not a regular file: 'fifo', 'dir', or a link to a device ('/dev/zero')."""

    kind: str


@dataclass(frozen=True)
class Case:
    id: str
    files: dict
    argv: tuple
    code: int
    first: str
    isolated: bool = False
    env: dict = field(default_factory=dict)


def study(extra: str = "", *, base: str = BASE, name: str = "study.yaml", **more) -> dict:
    return {name: base + extra, **more}


def edit(old: str, new: str, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def bot(old: str | None = None, new: str = "", *, text: str | None = None, **more) -> dict:
    """A robot folder 'bot' (mini_biped with one edit) and a study that uses it."""
    robot = text if text is not None else (edit(old, new, ROBOT) if old is not None else ROBOT)
    return {"bot/robot.yaml": robot, "bot/mini_biped.urdf": Copy(MINI / "mini_biped.urdf"), **more}


def section(key: str, value: str) -> dict:
    """A robot folder whose robot.yaml has the whole top-level `key` block replaced by `value`."""
    lines, out, skipping = ROBOT.splitlines(keepends=True), [], False
    for line in lines:
        if line.startswith(f"{key}:"):
            out.append(f"{key}: {value}\n")
            skipping = True
            continue
        if skipping and (line.startswith((" ", "\t")) or not line.strip()):
            continue
        skipping = False
        out.append(line)
    return bot(text="".join(out))


VALIDATE = ("validate", "study.yaml")
BUILD = ("validate", "study.yaml", "--build")  # the problem built too (no solve): what only it checks
CHECK_BOT = ("check-model", "bot")
RUN = "motionopt run: error: "

# BASE on Talos in double support (same line numbers); `held` puts a motion.object on line 7
TALOS = BASE.replace("robot: mini_biped", "robot: talos").replace("[right_foot]", "[right_foot, left_foot]") \
    .replace("crouch", "half_sitting")
DOUBLE = BASE.replace("[right_foot]", "[right_foot, left_foot]")  # mini_biped, both feet on the ground
TALOS_HANDS = "[gripper_left_base_link, gripper_right_base_link]"


def held(obj: str, base: str = BASE, extra: str = "") -> dict:
    """A study whose motion carries `obj` (the flow mapping of motion.object, line 7)."""
    posture = next(line for line in base.splitlines() if line.startswith("  initial_posture:"))
    return {"study.yaml": edit(posture, f"{posture}\n  object: {obj}", base) + extra}


def constrained(*terms: str, base: str = BASE) -> dict:
    """A study with constraints [terms...] on line 9."""
    return {"study.yaml": base + "constraints: [" + ", ".join(terms) + "]\n"}


def bomb(levels: int = 9, width: int = 10, indent: str = "") -> str:
    """A billion-laughs alias bomb: `levels` lists each holding `width` aliases of the previous."""
    lines = [f"{indent}a0: &a0 [{', '.join(['lol'] * width)}]"]
    for i in range(1, levels):
        lines.append(f"{indent}a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


def nested(n: int) -> str:
    return "[" * n + "]" * n


SRDF = """<?xml version="1.0"?>
<robot name="mini_biped">
  <group_state name="bent" group="all">
    <joint name="left_knee" value="0.5"/>
  </group_state>
</robot>
"""

CASES: list[Case] = [
    # ---- YAML: what plain data cannot hold -------------------------------------------------
    Case("yaml complex key (list)", study("? [a, b]\n: 1\n"), VALIDATE, 2,
         V + "study.yaml:9: a list or mapping used as a mapping key (expected a name)"),
    Case("yaml complex key (mapping)", study("? {a: 1}\n: 1\n"), VALIDATE, 2,
         V + "study.yaml:9: a list or mapping used as a mapping key"),
    Case("yaml !!set", study("description: !!set {a, b}\n"), VALIDATE, 2,
         V + "study.yaml:9: tag '!!set' is not plain data"),
    Case("yaml !!set in a sweep", study("sweep: {grid: {description: !!set {a, b}}}\n"), VALIDATE, 2,
         V + "study.yaml:9: tag '!!set' is not plain data"),
    Case("yaml !!binary", study("description: !!binary aGVsbG8=\n"), VALIDATE, 2,
         V + "study.yaml:9: tag '!!binary' is not plain data"),
    Case("yaml !!omap", study("description: !!omap [a: 1]\n"), VALIDATE, 2,
         V + "study.yaml:9: tag '!!omap' is not plain data"),
    Case("yaml !!python/object", study("description: !!python/object/apply:os.system ['true']\n"),
         VALIDATE, 2, V + "study.yaml:9: tag '!!python/object/apply:os.system' is not plain data"),
    Case("yaml custom tag", study("description: !include secrets.yaml\n"), VALIDATE, 2,
         V + "study.yaml:9: tag '!include' is not plain data"),
    Case("yaml implicit date", study("description: 2024-01-01\n"), VALIDATE, 2,
         V + "study.yaml:9: a date or time is not plain data"),
    Case("yaml date in post.checks", study("post: {checks: {rest_posture: 2024-01-01 10:00:00}}\n"),
         VALIDATE, 2, V + "study.yaml:9: a date or time is not plain data"),
    Case("yaml alias bomb", study("description: x\n" + bomb()), VALIDATE, 2,
         V + "study.yaml:14: more than 50000 values once aliases are expanded (raise it with "
         "MOTIONOPT_MAX_YAML_NODES=N)", isolated=True),
    Case("yaml alias bomb in post.checks", study("post:\n  checks:\n" + bomb(indent="    ")), VALIDATE, 2,
         V + "study.yaml:15: more than 50000 values once aliases are expanded", isolated=True),
    Case("yaml alias bomb of mappings",
         study("x0: &x0 {a: 1, b: 1, c: 1, d: 1, e: 1, f: 1, g: 1, h: 1}\n"
               + "".join(f"x{i}: &x{i} {{a: *x{i - 1}, b: *x{i - 1}, c: *x{i - 1}, d: *x{i - 1}, "
                         f"e: *x{i - 1}, f: *x{i - 1}, g: *x{i - 1}, h: *x{i - 1}}}\n" for i in range(1, 9))),
         VALIDATE, 2, V + "study.yaml:13: more than 50000 values once aliases are expanded", isolated=True),
    Case("yaml alias bomb under a raised limit", study("description: x\n" + bomb()), VALIDATE, 2,
         V + "study.yaml:15: more than 1000000 values once aliases are expanded", isolated=True,
         env={"MOTIONOPT_MAX_YAML_NODES": "1000000"}),
    Case("yaml recursive alias", study("description: &a [*a]\n"), VALIDATE, 2,
         V + "study.yaml:9: an alias refers to a value that contains it"),
    Case("yaml 20000 nested lists", study("description: " + nested(20000) + "\n"), VALIDATE, 2,
         V + "study.yaml:9: nested more than 64 levels deep (raise it with MOTIONOPT_MAX_YAML_DEPTH=N)",
         isolated=True),
    Case("yaml 65 nested mappings", study("description: " + "{a: " * 65 + "1" + "}" * 65 + "\n"),
         VALIDATE, 2, V + "study.yaml:9: nested more than 64 levels deep"),
    Case("yaml nesting through aliases",
         study("a: &a " + nested(40) + "\nb: &b [*a]\n" + "".join(f"c{i}: &c{i} [*{'b' if i == 0 else f'c{i - 1}'}]\n"
                                                               for i in range(30))),
         VALIDATE, 2, V + "study.yaml:34: nested more than 64 levels deep once aliases are expanded"),
    Case("yaml nesting limit raised", study("description: " + nested(70) + "\n"), VALIDATE, 2,
         V + "study.yaml:9: description: got [[[[[", env={"MOTIONOPT_MAX_YAML_DEPTH": "100"}),
    Case("yaml depth limit not a number", study(), VALIDATE, 2,
         V + "MOTIONOPT_MAX_YAML_DEPTH: expected a positive integer, got 'deep'",
         env={"MOTIONOPT_MAX_YAML_DEPTH": "deep"}),
    Case("yaml duplicate key", study("friction: {c_r: 1}\nfriction: {c_r: 2}\n"), VALIDATE, 2,
         V + "study.yaml:10: malformed YAML: duplicate key 'friction'"),
    Case("yaml duplicate key in a merge", study("f: &f {c_r: 1}\nfriction: {<<: *f, c_r: 2, c_r: 3}\n"),
         VALIDATE, 2, V + "study.yaml:10: malformed YAML: duplicate key 'c_r'"),
    Case("yaml tab indentation", study("motion:\n\tduration: 1\n", base=BASE.replace("motion:", "motio:")),
         VALIDATE, 2, V + "study.yaml:10: malformed YAML:"),
    Case("yaml unterminated quote", study("description: 'open\n"), VALIDATE, 2,
         V + "study.yaml:10: malformed YAML:"),
    Case("yaml unclosed flow list", study("description: [a, b\n"), VALIDATE, 2,
         V + "study.yaml:10: malformed YAML:"),
    Case("yaml two documents", study("---\nname: other\n"), VALIDATE, 2,
         V + "study.yaml:9: malformed YAML: expected a single document in the stream"),
    Case("yaml NUL byte", {"study.yaml": BASE + "description: a\x00b\n"}, VALIDATE, 2,
         V + "study.yaml:9: malformed YAML:"),
    Case("yaml not UTF-8", {"study.yaml": BASE.encode() + b"description: \xff\xfe\n"}, VALIDATE, 2,
         V + "study.yaml: cannot read study file: not UTF-8 text (byte 146)"),
    Case("yaml empty file", {"study.yaml": ""}, VALIDATE, 2,
         V + "study.yaml: empty study file (expected a mapping with name, robot, motion, criteria)"),
    Case("yaml only a comment", {"study.yaml": "# nothing\n"}, VALIDATE, 2, V + "study.yaml: empty study file"),
    Case("yaml top-level list", {"study.yaml": "- name: kick\n"}, VALIDATE, 2,
         V + "study.yaml:1: got list at the top level (expected a mapping"),
    Case("yaml top-level number", {"study.yaml": "42\n"}, VALIDATE, 2,
         V + "study.yaml:1: got int at the top level"),
    Case("file too large", study("# " + "x" * 80 + "\n" + ("#" + "y" * 1000 + "\n") * 1100), VALIDATE, 2,
         V + "study.yaml: study file is 1", isolated=True),
    Case("file is /dev/zero", {"study.yaml": Special("/dev/zero")}, VALIDATE, 2,
         V + "study.yaml: study file is not a regular file (a device, pipe or socket), expected a YAML file",
         isolated=True),
    Case("file is /dev/zero, named directly", {}, ("validate", "/dev/zero"), 2,
         V + "/dev/zero: study file is not a regular file", isolated=True),
    Case("file is a FIFO", {"study.yaml": Special("fifo")}, VALIDATE, 2,
         V + "study.yaml: study file is not a regular file", isolated=True),
    Case("file is a directory", {"study.yaml": Special("dir")}, VALIDATE, 2,
         V + "study.yaml: study file is a directory, expected a YAML file"),
    Case("file missing", {}, VALIDATE, 2, V + "study.yaml: study file not found"),
    Case("file missing for run", {}, ("run", "study.yaml"), 2,
         "motionopt run: error: study.yaml: study file not found"),

    # ---- names, numbers, keywords -------------------------------------------------------------
    Case("name of 5000 characters", {"study.yaml": edit("name: kick", "name: " + "k" * 5000)}, VALIDATE, 2,
         V + "study.yaml:1: name: 5000 characters (expected a folder name of at most 100"),
    Case("name of 5000 characters, run", {"study.yaml": edit("name: kick", "name: " + "k" * 5000)},
         ("run", "study.yaml"), 2, "motionopt run: error: study.yaml:1: name: 5000 characters"),
    Case("name with a slash", {"study.yaml": edit("name: kick", "name: ../../etc")}, VALIDATE, 2,
         V + "study.yaml:1: name: got '../../etc' (expected a folder name"),
    Case("name with a NUL", {"study.yaml": edit("name: kick", 'name: "ki\\0ck"')}, VALIDATE, 2,
         V + "study.yaml:1: name: got 'ki\\x00ck' (expected a folder name"),
    Case("name empty", {"study.yaml": edit("name: kick", "name: ''")}, VALIDATE, 2,
         V + "study.yaml:1: name: empty string"),
    Case("name a list", {"study.yaml": edit("name: kick", "name: [kick]")}, VALIDATE, 2,
         V + "study.yaml:1: name: got ['kick'] (expected a non-empty string)"),
    Case("name missing", {"study.yaml": edit("name: kick\n", "")}, VALIDATE, 2,
         V + "study.yaml:1: name: required field is missing"),
    Case("robot a list", {"study.yaml": edit("robot: mini_biped", "robot: [mini_biped]")}, VALIDATE, 2,
         V + "study.yaml:2: robot: got ['mini_biped'] (expected a non-empty string)"),
    Case("robot unknown", {"study.yaml": edit("robot: mini_biped", "robot: mini_bipd")}, VALIDATE, 2,
         V + "study.yaml:2: robot: unknown robot 'mini_bipd': no robot.yaml found (did you mean 'mini_biped'?)"),
    Case("robot /dev/zero", {"study.yaml": edit("robot: mini_biped", "robot: /dev/zero")}, VALIDATE, 2,
         V + "study.yaml:2: robot: unknown robot '/dev/zero': no robot.yaml found"),
    Case("motion a list", {"study.yaml": BASE.replace("motion:\n  duration: 0.8\n  contacts: [right_foot]\n"
                                                      "  initial_posture: crouch\n", "motion: [1, 2]\n")},
         VALIDATE, 2, V + "study.yaml:3: motion: got [1, 2] (expected a mapping)"),
    Case("duration a string", {"study.yaml": edit("duration: 0.8", "duration: fast")}, VALIDATE, 2,
         V + "study.yaml:4: motion.duration: got 'fast' (expected a number > 0)"),
    Case("duration NaN", {"study.yaml": edit("duration: 0.8", "duration: .nan")}, VALIDATE, 2,
         V + "study.yaml:4: motion.duration: got nan (expected a number > 0)"),
    Case("duration infinite", {"study.yaml": edit("duration: 0.8", "duration: .inf")}, VALIDATE, 2,
         V + "study.yaml:4: motion.duration: got inf (expected a number > 0)"),
    Case("duration 1e300", {"study.yaml": edit("duration: 0.8", "duration: 1.0e+300")}, VALIDATE, 2,
         V + "study.yaml:4: motion.duration: 200 Hz over up to 1e+300 s is 2e+302 reference samples, more "
         "than the limit of 2000000"),
    Case("duration bounds of a year", {"study.yaml": edit("duration: 0.8", "duration: 1.0\n  free_time: true\n"
                                                          "  duration_bounds: [0.5, 31536000.0]")},
         VALIDATE, 2, V + "study.yaml:6: motion.duration_bounds: 200 Hz over up to 3.1536e+07 s is 6.31e+09 reference samples"),
    Case("huge integer", {"study.yaml": edit("duration: 0.8", "duration: " + "9" * 400)}, VALIDATE, 2,
         V + "study.yaml:4: motion.duration: got 99999"),
    Case("rest_order 3", {"study.yaml": edit("duration: 0.8", "duration: 0.8\n  rest_order: 3")}, VALIDATE, 2,
         V + "study.yaml:5: motion.rest_order: got 3 (expected an integer in [1, 2])"),
    Case("contacts a mapping", {"study.yaml": edit("[right_foot]", "{right_foot: 1}")}, VALIDATE, 2,
         V + "study.yaml:5: motion.contacts: got {right_foot: 1} (expected a list of a non-empty string)"),
    Case("contact unknown", {"study.yaml": edit("[right_foot]", "[right_fot]")}, VALIDATE, 2,
         V + "study.yaml:5: motion.contacts[0]: unknown contact 'right_fot' for robot 'mini_biped' (did you mean "
         "'right_foot'?)"),
    Case("initial posture a list", {"study.yaml": edit("initial_posture: crouch", "initial_posture: [crouch]")},
         VALIDATE, 2, V + "study.yaml:6: motion.initial_posture: got ['crouch'] (expected a posture name or a mapping"),
    Case("initial posture joints a list",
         {"study.yaml": edit("initial_posture: crouch", "initial_posture: {joints: [left_knee]}")}, VALIDATE, 2,
         V + "study.yaml:6: motion.initial_posture.joints: got ['left_knee'] (expected a mapping)"),
    Case("initial posture joint a string",
         {"study.yaml": edit("initial_posture: crouch", "initial_posture: {joints: {left_knee: bent}}")},
         VALIDATE, 2, V + "study.yaml:6: motion.initial_posture.joints.left_knee: got 'bent' (expected a number)"),
    Case("initial posture unknown", {"study.yaml": edit("initial_posture: crouch", "initial_posture: crooch")},
         VALIDATE, 2, V + "study.yaml:6: motion.initial_posture: unknown posture 'crooch' for robot 'mini_biped' "
         "(did you mean 'crouch'?)"),
    Case("final posture a number", {"study.yaml": edit("initial_posture: crouch",
                                                       "initial_posture: crouch\n  final_posture: 3")},
         VALIDATE, 2, V + "study.yaml:7: motion.final_posture: got 3 (expected a posture name or a mapping"),
    Case("mapping keys that are numbers", {"study.yaml": edit("initial_posture: crouch",
                                                              "initial_posture: {joints: {1: 0.5}}")},
         VALIDATE, 2, V + "study.yaml:6: motion.initial_posture.joints: got the key 1 (expected a name: quote it to make it a string)"),
    Case("extra mass negative", study("  extra_masses: [{frame: hand, mass: -1}]\n",
                                      base=BASE.replace("criteria:\n  - {type: energy}\n", "")
                                      + "") | {"study.yaml": edit("initial_posture: crouch",
                                                                  "initial_posture: crouch\n  extra_masses: "
                                                                  "[{frame: hand, mass: -1}]")},
         VALIDATE, 2, V + "study.yaml:7: motion.extra_masses[0].mass: got -1 (expected a number >= 0)"),
    Case("fixed joint a list", {"study.yaml": edit("initial_posture: crouch",
                                                   "initial_posture: crouch\n  fixed_joints: {left_knee: [1]}")},
         VALIDATE, 2, V + "study.yaml:7: motion.fixed_joints.left_knee: got [1] (expected a number or 'initial')"),
    Case("criteria a mapping", {"study.yaml": edit("criteria:\n  - {type: energy}\n", "criteria: {type: energy}\n")},
         VALIDATE, 2, V + "study.yaml:7: criteria: got {type: 'energy'} (expected a non-empty list"),
    Case("criterion a string", {"study.yaml": edit("- {type: energy}", "- energy")}, VALIDATE, 2,
         V + "study.yaml:8: criteria[0]: got 'energy'"),
    Case("criterion type a list", {"study.yaml": edit("{type: energy}", "{type: [energy]}")}, VALIDATE, 2,
         V + "study.yaml:8: criteria[0].type: "),
    Case("constraint type unknown", study("constraints: [{type: self_colision}]\n"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].type: unknown constraint type 'self_colision'"),
    Case("constraint frame a list", study("constraints: [{type: half_plane, frame: [a], normal: [0, 0, 1], "
                                          "point: [0, 0, 0]}]\n"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].frame: got ['a'] (expected a non-empty string)"),
    Case("constraint frame unknown", study("constraints: [{type: half_plane, frame: hnd, normal: [0, 0, 1], "
                                           "point: [0, 0, 0]}]\n"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].frame: unknown frame 'hnd' for robot 'mini_biped'"),
    Case("constraint normal zero", study("constraints: [{type: half_plane, frame: hand, normal: [0, 0, 0], "
                                         "point: [0, 0, 0]}]\n"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].normal: must not be the zero vector"),
    Case("constraint at 2", study("constraints: [{type: body_position, frame: hand, at: 2, position: initial}]\n"),
         VALIDATE, 2, V + "study.yaml:9: constraints[0].at: got 2 (expected a number in [0, 1])"),
    Case("constraint at 5000 instants",
         study("constraints: [{type: body_position, frame: hand, position: initial, at: ["
               + ", ".join(f"{i / 5000:.4f}" for i in range(5000)) + "]}]\n"),
         VALIDATE, 2, V + "study.yaml:9: constraints[0].at: 5000 instants of criteria and constraints is more than "
         "the limit of 1000"),
    Case("joint limits override unordered", study("constraints: [{type: joint_limits, overrides: "
                                                  "{left_knee: [1, 0]}}]\n"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].overrides.left_knee: limits not ordered"),
    Case("postures a list", study("postures: [grasp]\n"), VALIDATE, 2,
         V + "study.yaml:9: postures: got ['grasp'] (expected a mapping)"),
    Case("exports format unknown", study("exports: {formats: [fmu4]}\n"), VALIDATE, 2,
         V + "study.yaml:9: exports.formats[0]: "),
    Case("dashboard selector of nothing", study("dashboard: {compare_with: ['friction.c_r=10']}\n"), VALIDATE, 2,
         V + "study.yaml:9: dashboard.compare_with[0]: 'friction.c_r' is not a swept parameter"),
    Case("description a mapping", study("description: {a: 1}\n"), VALIDATE, 2,
         V + "study.yaml:9: description: got {a: 1} (expected a string or null)"),
    Case("unknown top key", study("frictoin: {c_r: 3}\n"), VALIDATE, 2,
         V + "study.yaml:9: frictoin: unknown key 'frictoin' (did you mean 'friction'?)"),

    # ---- solver ------------------------------------------------------------------------------
    Case("max_iter 1e26", study("solver: {max_iter: 100000000000000000000000000}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.max_iter: got 100000000000000000000000000 (expected an integer in "
         "[0, 2147483647])"),
    Case("max_iter '1e26'", study("solver: {max_iter: 1e26}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.max_iter: got '1e26' (expected an integer in [0, 2147483647])"),
    Case("max_iter 1.0e+26", study("solver: {max_iter: 1.0e+26}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.max_iter: got 1e+26 (expected an integer in [0, 2147483647])"),
    Case("max_iter negative", study("solver: {max_iter: -1}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.max_iter: got -1"),
    Case("tol zero", study("solver: {tol: 0.0}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.tol: got 0.0 (expected a number > 0)"),
    Case("print_level 13", study("solver: {print_level: 13}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.print_level: got 13 (expected an integer in [0, 12])"),
    Case("time_limit zero", study("solver: {time_limit: 0}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.time_limit: got 0 (expected a number > 0)"),
    Case("linear solver ma57 (no HSL)", study("solver: {linear_solver: ma57}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.linear_solver: linear solver 'ma57' is not available: IPOPT cannot load it"),
    Case("linear solver ma57 (no HSL), run", study("solver: {linear_solver: ma57}\n"), ("run", "study.yaml"), 2,
         "motionopt run: error: study.yaml:9: solver.linear_solver: linear solver 'ma57' is not available"),
    Case("linear solver in options", study("solver: {options: {linear_solver: ma27}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.linear_solver: linear solver 'ma27' is not available"),
    Case("linear solver unknown", study("solver: {linear_solver: superlu}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.linear_solver: unknown value 'superlu' (did you mean 'spral'?; expected one of: "
         "'mumps', 'spral'"),
    Case("linear solver a library path", study("solver: {linear_solver: /tmp/libevil.so}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.linear_solver: got '/tmp/libevil.so'"),
    Case("option hsllib", study("solver: {options: {hsllib: /tmp/libevil.so}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.hsllib: IPOPT option 'hsllib' loads a library: a study may not set it"),
    Case("option pardisolib", study("solver: {options: {pardisolib: /tmp/libevil.so}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.pardisolib: IPOPT option 'pardisolib' loads a library"),
    Case("option output_file", study("solver:\n  options:\n    mu_init: 0.1\n    output_file: /etc/passwd\n"),
         VALIDATE, 2, V + "study.yaml:12: solver.options.output_file: IPOPT option 'output_file' writes a file"),
    Case("option option_file_name", study("solver: {options: {option_file_name: /etc/shadow}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.option_file_name: IPOPT option 'option_file_name' reads a file"),
    Case("option file_print_level", study("solver: {options: {file_print_level: 12}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.file_print_level: IPOPT option 'file_print_level' configures output_file"),
    Case("option print_options_documentation", study("solver: {options: {print_options_documentation: 'yes'}}\n"),
         VALIDATE, 2, V + "study.yaml:9: solver.options.print_options_documentation: unknown or not allowed IPOPT "
         "option"),
    Case("option unknown", study("solver: {options: {mu_initt: 0.1}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.mu_initt: unknown or not allowed IPOPT option 'mu_initt' (did you mean "
         "'mu_init'?)"),
    Case("option keyword wrong", study("solver: {options: {mu_strategy: adaptiv}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.mu_strategy: got 'adaptiv' (did you mean 'adaptive'?"),
    Case("option number a string", study("solver: {options: {mu_init: small}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.mu_init: got 'small' (expected a number > 0)"),
    Case("option integer a float", study("solver: {options: {max_iter: 10.5}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.max_iter: got 10.5 (expected an integer >= 0 and <= 2147483647)"),
    Case("option integer too large", study("solver: {options: {max_iter: 4294967296}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.max_iter: got 4294967296"),
    Case("option out of IPOPT's range", study("solver: {options: {bound_frac: 0.9}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.bound_frac: got 0.9 (expected a number > 0 and <= 0.5)"),
    Case("option yes/no a number", study("solver: {options: {warm_start_init_point: 3}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.warm_start_init_point: got 3 (expected one of: 'yes', 'no'"),
    Case("option a list", study("solver: {options: {mu_init: [0.1]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.mu_init: got [0.1]"),
    Case("option swept to a library",
         study("sweep: {grid: {solver.options.hsllib: [/tmp/a.so, /tmp/b.so]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.options.hsllib: IPOPT option 'hsllib' loads a library: a study may not set it"),
    Case("warm start folder missing", study("solver: {warm_start: ../nowhere}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.warm_start: '../nowhere' is not a finished run folder"),
    Case("warm start /dev/zero", study("solver: {warm_start: /dev/zero}\n"), VALIDATE, 2,
         V + "study.yaml:9: solver.warm_start: '/dev/zero' is not a finished run folder"),

    # ---- sizes ------------------------------------------------------------------------------
    Case("integration points 1e8", study("discretization: {integration_points: 100000000}\n"), VALIDATE, 2,
         V + "study.yaml:9: discretization.integration_points: 100000000 integration points is more than the limit "
         "of 2001 (about 2.25 TB of memory for 13 joints; raise it with MOTIONOPT_MAX_INTEGRATION_POINTS=N)"),
    Case("integration points 1e8, run", study("discretization: {integration_points: 100000000}\n"),
         ("run", "study.yaml"), 2, "motionopt run: error: study.yaml:9: discretization.integration_points: "
         "100000000 integration points is more than the limit of 2001"),
    Case("integration points within a raised limit", study("discretization: {integration_points: 3001}\n"),
         VALIDATE, 0, "", env={"MOTIONOPT_MAX_INTEGRATION_POINTS": "5000"}),
    Case("constraint points 1e8", study("discretization: {constraint_points: 100000000}\n"), VALIDATE, 2,
         V + "study.yaml:9: discretization.constraint_points: 100000000 constraint points is more than the limit of "
         "1001"),
    Case("dense factor 1e8", study("discretization: {dense_factor: 100000000}\n"), VALIDATE, 2,
         V + "study.yaml:9: discretization.dense_factor: 1300000000 dense points (100000000 x 13 constraint points) "
         "is more than the limit of 100000"),
    Case("coefficients 5e7", study("discretization: {coefficients: 50000000}\n"), VALIDATE, 2,
         V + "study.yaml:9: discretization.coefficients: 50000000 coefficients is more than the limit of 200"),
    Case("degree 1e6", study("discretization: {degree: 1000000}\n"), VALIDATE, 2,
         V + "study.yaml:9: discretization.coefficients: 9 coefficients cannot carry a degree-1000000 B-spline"),
    Case("post rate 1e12", study("post: {rate: 1000000000000.0}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.rate: 1e+12 Hz over up to 0.8 s is 8e+11 reference samples, more than the limit "
         "of 2000000"),
    Case("retime factor 1e-9", study("post: {retime_factor: 1.0e-9}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.retime_factor: 200 Hz over up to 0.8 s with its retimed copy is 1.6e+11 reference "
         "samples"),
    Case("post rate 1e12 but post disabled", study("post: {enabled: false, rate: 1000000000000.0}\n"), VALIDATE,
         0, ""),
    Case("sweep of 1000 x 1000", study("sweep:\n  grid:\n    friction.c_r: [" + ", ".join(str(i + 1) for i in range(1000))
                                       + "]\n    solver.tol: [" + ", ".join(f"{(i + 1) * 1e-9:.3e}" for i in range(1000))
                                       + "]\n"), VALIDATE, 2,
         V + "study.yaml:9: sweep: 1000 x 1000 = 1000000 points is more than the limit of 10000 (raise it with "
         "--max-points N or MOTIONOPT_MAX_SWEEP_POINTS=N)", isolated=True),
    Case("sweep over --max-points", study("sweep: {grid: {friction.c_r: [1, 2, 3]}}\n"),
         ("validate", "study.yaml", "--max-points", "2"), 2,
         V + "study.yaml:9: sweep: 3 points is more than the limit of 2"),
    Case("sweep over --max-points, run", study("sweep: {grid: {friction.c_r: [1, 2, 3]}}\n"),
         ("run", "study.yaml", "--max-points", "2"), 2, "motionopt run: error: study.yaml:9: sweep: 3 points"),
    Case("--max-points 0", study(), ("validate", "study.yaml", "--max-points", "0"), 2,
         V + "--max-points: must be >= 1, got 0"),
    Case("sweep point with a huge value", study("sweep: {grid: {discretization.integration_points: [61, "
                                                "100000000]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: discretization.integration_points: 100000000 integration points is more than the limit "
         "of 2001 (about 2.25 TB of memory for 13 joints; raise it with MOTIONOPT_MAX_INTEGRATION_POINTS=N) (sweep "
         "point 2: discretization.integration_points=100000000)"),
    Case("sweep empty list", study("sweep: {grid: {friction.c_r: []}}\n"), VALIDATE, 2,
         V + "study.yaml:9: sweep.grid.friction.c_r: empty list"),
    Case("sweep unknown path", study("sweep: {grid: {friction.cr: [1, 2]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: sweep.grid.friction.cr: 'friction' has no field 'cr' (did you mean 'c_r'?)"),
    Case("sweep zip unequal", study("sweep: {zip: {friction.c_r: [1, 2], solver.tol: [0.1]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: sweep.zip.solver.tol: 1 values but zip 'friction.c_r' has 2"),
    Case("sweep value of the wrong type", study("sweep: {grid: {friction.c_r: [1, fast]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: friction.c_r: got 'fast' (expected a number > 0) (sweep point 2: friction.c_r='fast')"),
    Case("sweep of the sweep", study("sweep: {grid: {sweep.grid: [1, 2]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: sweep.grid.sweep.grid: 'sweep' cannot be swept"),

    Case("simulate plant_step 1e-12", study("simulate: {enabled: true, plant_step: 1.0e-12}\n"), VALIDATE, 2,
         V + "study.yaml:9: simulate.plant_step: 2.3e+12 plant steps over 2.3 s (settle + motion + hold) is more "
         "than the limit of 5000000 (raise it with MOTIONOPT_MAX_SIMULATION_STEPS=N)"),
    Case("simulate hold of 30 years", study("simulate: {enabled: true, hold: 1.0e+9}\n"), VALIDATE, 2,
         V + "study.yaml:9: simulate.hold: 1e+12 plant steps over 1e+09 s"),
    Case("simulate record_rate 1e12", study("simulate: {enabled: true, record_rate: 1.0e+12}\n"), VALIDATE, 2,
         V + "study.yaml:9: simulate.record_rate: 1e+12 Hz over 2.3 s is 2.3e+12 recorded samples"),
    Case("simulate control_rate 1e-6", study("simulate: {enabled: true, control_rate: 1.0e-6}\n"), VALIDATE, 2,
         V + "study.yaml:9: simulate.control_rate: the control period 1 / simulate.control_rate = 1e+06 s is longer "
         "than the 2.3 s simulated (settle + motion + hold)", isolated=True),
    Case("simulate control period longer than the shortest free-time motion",
         {"study.yaml": edit("duration: 0.8", "duration: 1.0\n  free_time: true\n  duration_bounds: [0.5, 3.0]")
          + "simulate: {enabled: true, settle: 0.0, hold: 0.0, control_rate: 1.0}\n"}, VALIDATE, 2,
         V + "study.yaml:11: simulate.control_rate: the control period 1 / simulate.control_rate = 1 s is longer "
         "than the 0.5 s simulated (settle + shortest motion + hold)"),
    Case("simulate control period within the span", study("simulate: {enabled: true, control_rate: 0.5}\n"),
         VALIDATE, 0, ""),
    Case("simulate control_rate 1e9 but disabled", study("simulate: {enabled: false, plant_step: 1.0e-9, "
                                                         "control_rate: 1.0e+9}\n"), VALIDATE, 0, ""),
    Case("simulate control period a tenth of a plant step", study("simulate: {plant_step: 0.01, control_rate: 1000}\n"),
         VALIDATE, 2, V + "study.yaml:9: simulate.control_rate: the control period 1 / simulate.control_rate = "
         "0.001 s is not a whole number of plant steps (simulate.plant_step = 0.01 s)"),
    Case("simulate plant_step not dividing the control period", study("simulate: {enabled: true, plant_step: "
                                                                      "0.0003}\n"), VALIDATE, 2,
         V + "study.yaml:9: simulate.plant_step: the control period 1 / simulate.control_rate = 0.001 s is not a "
         "whole number of plant steps (simulate.plant_step = 0.0003 s)"),
    Case("simulate control period two plant steps", study("simulate: {enabled: true, plant_step: 0.0005}\n"),
         VALIDATE, 0, ""),
    Case("simulate delay variant not a whole number of plant steps",
         study("simulate: {enabled: true, plant_step: 0.0004, control_rate: 1250, robustness: [ground_soft, "
               "delay_1ms]}\n"), VALIDATE, 2,
         V + "study.yaml:9: simulate.robustness[1]: variant 'delay_1ms' delays commands by 0.001 s, not a whole "
         "number of plant steps (simulate.plant_step = 0.0004 s)"),
    Case("simulate a list", study("simulate: [enabled]\n"), VALIDATE, 2,
         V + "study.yaml:9: simulate: got ['enabled'] (expected a mapping)"),
    Case("simulate --plant-step 0", {"sim/reference.npz": Special("mini_reference")},
         ("simulate", "sim", "--plant-step", "0"), 2,
         "motionopt simulate: error: --plant-step: got 0.0 (expected a finite number > 0)"),
    Case("simulate --plant-step 1e-12", {"sim/reference.npz": Special("mini_reference")},
         ("simulate", "sim", "--plant-step", "1e-12"), 2,
         "motionopt simulate: error: --plant-step: 3.5e+12 plant steps over 3.5 s"),
    Case("simulate --control-rate 1e-6", {"sim/reference.npz": Special("mini_reference")},
         ("simulate", "sim", "--control-rate", "1e-6"), 2,
         "motionopt simulate: error: --control-rate: the control period 1 / --control-rate = 1e+06 s is longer "
         "than the 3.5 s simulated (settle + motion + hold)", isolated=True),
    Case("simulate --plant-step not dividing the control period", {"sim/reference.npz": Special("mini_reference")},
         ("simulate", "sim", "--plant-step", "0.003"), 2,
         "motionopt simulate: error: --plant-step: the control period 1 / --control-rate = 0.001 s is not a whole "
         "number of plant steps (--plant-step = 0.003 s)"),
    Case("simulate --robustness delay not whole plant steps", {"sim/reference.npz": Special("mini_reference")},
         ("simulate", "sim", "--plant-step", "0.0004", "--control-rate", "1250", "--robustness", "delay_1ms"), 2,
         "motionopt simulate: error: --robustness: variant 'delay_1ms' delays commands by 0.001 s, not a whole "
         "number of plant steps (--plant-step = 0.0004 s)"),
    Case("simulate --hold nan", {"sim/reference.npz": Special("mini_reference")},
         ("simulate", "sim", "--hold", "nan"), 2, "motionopt simulate: error: --hold: got nan"),

    # ---- extends ----------------------------------------------------------------------------
    Case("extends /dev/zero", study("extends: /dev/zero\n"), VALIDATE, 2,
         V + "study.yaml:9: extends: file '/dev/zero' not found", isolated=True),
    Case("extends itself", study("extends: study.yaml\n"), VALIDATE, 2,
         V + "study.yaml:9: extends: 'study.yaml' extends a file already in the chain"),
    Case("extends a missing file", study("extends: base.yaml\n"), VALIDATE, 2,
         V + "study.yaml:9: extends: file 'base.yaml' not found"),
    Case("extends a list", study("extends: [base.yaml]\n"), VALIDATE, 2,
         V + "study.yaml:9: extends: expected a path to a study file (a string)"),
    Case("extends a directory", study("extends: sub\n", **{"sub/x": "x"}), VALIDATE, 2,
         V + "study.yaml:9: extends: file 'sub' not found"),
    Case("extends a file with a bomb", study("extends: base.yaml\n", **{"base.yaml": bomb()}), VALIDATE, 2,
         V + "base.yaml:5: more than 50000 values once aliases are expanded", isolated=True),

    # ---- post.checks values, at load ------------------------------------------------------------
    Case("post.checks unknown", study("post: {checks: {acel_limits: 3}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.acel_limits: unknown post option (did you mean 'accel_limits'?)"),
    Case("post.checks a list", study("post: {checks: [accel_limits]}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks: got ['accel_limits'] (expected a mapping)"),
    Case("post.checks accel_limits count", study("post: {checks: {accel_limits: [1, 2]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.accel_limits: needs one number or 13 (one per joint of 'mini_biped'), got 2"),
    Case("post.checks accel_limits unknown joint", study("post: {checks: {accel_limits: {left_kne: 3}}}\n"),
         VALIDATE, 2, V + "study.yaml:9: post.checks.accel_limits: unknown joint 'left_kne' for robot 'mini_biped' "
         "(did you mean 'left_knee'?)"),
    Case("post.checks accel_limits a word", study("post: {checks: {accel_limits: fast}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.accel_limits: got 'fast' (expected a number > 0, one per joint"),
    Case("post.checks accel_limits negative", study("post: {checks: {accel_limits: -3}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.accel_limits: got -3 (expected a number > 0"),
    Case("post.checks jerk_limits false", study("post: {checks: {jerk_limits: false}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.jerk_limits: got False (expected a number > 0"),
    Case("post.checks rest_posture unknown", study("post: {checks: {rest_posture: stand}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.rest_posture: unknown posture 'stand' for robot 'mini_biped'"),
    Case("post.checks rest_posture count", study("post: {checks: {rest_posture: [0.1, 0.2]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.rest_posture: rest_posture needs 13 joint values, got shape (2,)"),
    Case("post.checks toppra_gridpoints 1e9", study("post: {checks: {toppra_gridpoints: 1000000000}}\n"),
         VALIDATE, 2, V + "study.yaml:9: post.checks.toppra_gridpoints: got 1000000000 (expected an integer in "
         "[2, 100000]; raise it with MOTIONOPT_MAX_TOPPRA_GRIDPOINTS=N)"),
    Case("post.checks transition speed 1e-9", study("post: {checks: {transition_velocity_fraction: 1.0e-9}}\n"),
         VALIDATE, 2, V + "study.yaml:9: post.checks.transition_velocity_fraction: got 1e-09 (expected a number in "
         "[0.001, 1])"),
    Case("post.checks jerk_time a string", study("post: {checks: {jerk_time: short}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.jerk_time: got 'short' (expected a number in [0.001, 60])"),
    Case("post.checks tol negative", study("post: {checks: {tol: -0.1}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.tol: got -0.1"),
    Case("post.checks toppra 'yes'", study("post: {checks: {toppra: 'yes'}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.toppra: got 'yes' (expected true or false)"),
    Case("post.checks transition_payload key", study("post: {checks: {transition_payload: {to_strat: true}}}\n"),
         VALIDATE, 2, V + "study.yaml:9: post.checks.transition_payload: unknown key 'to_strat' (did you mean "
         "'to_start'?)"),
    Case("post.checks transition_payload value", study("post: {checks: {transition_payload: {to_start: 3}}}\n"),
         VALIDATE, 2, V + "study.yaml:9: post.checks.transition_payload.to_start: to_start must be true or false"),
    Case("post.checks transition contact", study("post: {checks: {transition_contacts: [left_fot]}}\n"),
         VALIDATE, 2, V + "study.yaml:9: post.checks.transition_contacts[0]: unknown contact 'left_fot' for robot "
         "'mini_biped' (did you mean 'left_foot'?)"),
    Case("post.checks support unknown", study("post: {checks: {support: hand}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.support: unknown contact 'hand' for robot 'mini_biped'"),
    Case("post.checks others a string", study("post: {checks: {others: left_foot}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.others: got 'left_foot' (expected a list of contact names)"),
    Case("post.checks null", study("post: {checks: {toppra: null}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.toppra: got null"),
    Case("post.checks geometry 'no'", study("post: {checks: {geometry: 'no'}}\n"), VALIDATE, 2,
         V + "study.yaml:9: post.checks.geometry: got 'no' (expected true or false)"),
    Case("post.checks bad value, run", study("post: {checks: {jerk_time: short}}\n"), ("run", "study.yaml"), 2,
         "motionopt run: error: study.yaml:9: post.checks.jerk_time: got 'short'"),

    # ---- a carried object (motion.object) --------------------------------------------------------
    Case("object mass 1e300", held("{mass: 1.0e+300, hands: [hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.mass: got 1e+300 (expected a number > 0 and <= 10000)"),
    Case("object mass 1e6, built", held("{mass: 1000000.0, hands: [hand]}"), BUILD, 2,
         V + "study.yaml:7: motion.object.mass: got 1000000.0 (expected a number > 0 and <= 10000)"),
    Case("object mass zero", held("{mass: 0, hands: [hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.mass: got 0 (expected a number > 0 and <= 10000)"),
    Case("object mass negative", held("{mass: -8, hands: [hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.mass: got -8 (expected a number > 0"),
    Case("object mass NaN", held("{mass: .nan, hands: [hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.mass: got nan (expected a number > 0"),
    Case("object mass infinite", held("{mass: .inf, hands: [hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.mass: got inf (expected a number > 0"),
    Case("object mass a string", held("{mass: heavy, hands: [hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.mass: got 'heavy' (expected a number > 0"),
    Case("object mass missing", held("{hands: [hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.mass: required field is missing (expected a number > 0"),
    Case("object a list", held("[8.0, hand]"), VALIDATE, 2,
         V + "study.yaml:7: motion.object: got [8.0, 'hand'] (expected a mapping or null)"),
    Case("object unknown key", held("{mass: 1.0, hands: [hand], colour: red}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.colour: unknown key 'colour' (expected one of: mass, hands, size, "
         "inertia, position)"),
    Case("object hand unknown", held("{mass: 1.0, hands: [hnd]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands[0]: unknown frame 'hnd' for robot 'mini_biped' (did you mean "
         "'hand'?)"),
    Case("object hand unknown, run", held("{mass: 1.0, hands: [hnd]}"), ("run", "study.yaml"), 2,
         RUN + "study.yaml:7: motion.object.hands[0]: unknown frame 'hnd' for robot 'mini_biped'"),
    Case("object three hands", held("{mass: 1.0, hands: [hand, forearm, upper_arm]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands: 3 hands (expected one or two frame names: the first carries "
         "the object, the second holds it)"),
    Case("object hand twice", held("{mass: 1.0, hands: [hand, hand]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands: a hand is listed twice (expected one or two frames)"),
    Case("object hands a string", held("{mass: 1.0, hands: hand}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands: got 'hand' (expected a non-empty list of a non-empty string)"),
    Case("object hands empty", held("{mass: 1.0, hands: []}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands: empty list"),
    Case("object hand a number", held("{mass: 1.0, hands: [7]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands[0]: got 7 (expected a non-empty string)"),
    Case("object held by the world", held("{mass: 1.0, hands: [universe]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands[0]: frame 'universe' is fixed to the world (expected a frame on "
         "a body the robot moves)"),
    Case("object second hand on a leg", held("{mass: 1.0, hands: [hand, left_sole]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands: the arm of 'left_sole' cannot close the grasp: frame 'left_sole' "
         "hangs below 5 joints of the base; a closed-form arm needs 7"),
    Case("object second hand on the first's body", held("{mass: 1.0, hands: [hand, forearm]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands: the arm of 'forearm' cannot close the grasp"),
    Case("object with Talos' hands on mini_biped", held("{mass: 8.0, hands: " + TALOS_HANDS + "}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands[0]: unknown frame 'gripper_left_base_link' for robot 'mini_biped'"),
    Case("object with mini_biped's hand on Talos", held("{mass: 8.0, hands: [hand]}", TALOS), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands[0]: unknown frame 'hand' for robot 'talos'"),
    Case("object in both hands of one Talos arm", held("{mass: 8.0, hands: [gripper_left_base_link, "
                                                         "arm_left_7_link]}", TALOS), VALIDATE, 2,
         V + "study.yaml:7: motion.object.hands: 'gripper_left_base_link' and 'arm_left_7_link' are on the same "
         "arm (expected one hand per arm: the second arm follows from the first hand)"),
    Case("object of the lift on Talos", held("{mass: 8.0, size: [0.3, 0.3, 0.3], hands: " + TALOS_HANDS + "}",
                                             TALOS), VALIDATE, 0, ""),
    Case("object in one hand, built", held("{mass: 0.5, size: [0.1, 0.1, 0.1], hands: [hand]}"), BUILD, 0, ""),
    Case("object size of two values", held("{mass: 1.0, hands: [hand], size: [0.1, 0.2]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.size: got 2 items (expected [x, y, z] (3 numbers))"),
    Case("object size negative", held("{mass: 1.0, hands: [hand], size: [0.1, -0.2, 0.3]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.size[1]: got -0.2 (expected a number > 0 and <= 10)"),
    Case("object size 1e200, built", held("{mass: 1.0, hands: [hand], size: [1.0e+200, 1, 1]}"), BUILD, 2,
         V + "study.yaml:7: motion.object.size[0]: got 1e+200 (expected a number > 0 and <= 10)"),
    Case("object inertia a 3x3 matrix", held("{mass: 1.0, hands: [hand], inertia: [[1, 0, 0], [0, 1, 0], "
                                             "[0, 0, 1]]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.inertia: got a 3 x 3 matrix (expected the principal moments [Ixx, Iyy, "
         "Izz] about the centre"),
    Case("object inertia of two values", held("{mass: 1.0, hands: [hand], inertia: [1, 1]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.inertia: got 2 values (expected the principal moments"),
    Case("object inertia negative", held("{mass: 1.0, hands: [hand], inertia: [0.1, -0.1, 0.1]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.inertia[1]: got -0.1 (expected a number in [0, 1e+06])"),
    Case("object inertia of no rigid body", held("{mass: 1.0, hands: [hand], inertia: [0.1, 0.1, 0.5]}"),
         VALIDATE, 2, V + "study.yaml:7: motion.object.inertia[2]: 0.5 is more than the sum 0.2 of the other two "
         "moments: no rigid body has these principal moments"),
    Case("object inertia 1e300", held("{mass: 1.0, hands: [hand], inertia: [1.0e+300, 1.0e+300, 1.0e+300]}"),
         VALIDATE, 2, V + "study.yaml:7: motion.object.inertia[0]: got 1e+300"),
    Case("object position of two values", held("{mass: 1.0, hands: [hand], position: [0.3, 0.0]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.position: got 2 items (expected [x, y, z] (3 numbers))"),
    Case("object position 1e300", held("{mass: 1.0, hands: [hand], position: [1.0e+300, 0, 0]}"), VALIDATE, 2,
         V + "study.yaml:7: motion.object.position[0]: got 1e+300 (expected a number in [-100, 100])"),
    Case("object position far from the hand, built", held("{mass: 1.0, hands: [hand], position: [60, 0, 0.5]}"),
         BUILD, 2, V + "study.yaml:7: motion.object.position: the centre is 60 m from hand 'hand' at the initial "
         "posture (expected world coordinates [m] within 1 m of the hands; a larger object: give its size)"),
    Case("object mass swept to nothing", held("{mass: 1.0, hands: [hand]}",
                                              extra="sweep: {grid: {motion.object.mass: [1.0, 0.0]}}\n"), VALIDATE, 2,
         V + "study.yaml:10: motion.object.mass: got 0.0 (expected a number > 0 and <= 10000) (sweep point 2: "
         "motion.object.mass=0.0)"),

    # ---- the default constraint families -------------------------------------------------------
    Case("self_collision margin negative", constrained("{type: self_collision, margin: -0.01}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].margin: got -0.01 (expected a number in [0, 1])"),
    Case("self_collision margin in millimetres", constrained("{type: self_collision, margin: 5}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].margin: got 5 (expected a number in [0, 1])"),
    Case("self_collision margin 1e300", constrained("{type: self_collision, margin: 1.0e+300}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].margin: got 1e+300 (expected a number in [0, 1])"),
    Case("self_collision margin NaN", constrained("{type: self_collision, margin: .nan}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].margin: got nan"),
    Case("self_collision activation infinite", constrained("{type: self_collision, activation: .inf}"),
         VALIDATE, 2, V + "study.yaml:9: constraints[0].activation: got inf (expected a number >= 0)"),
    Case("self_collision smoothing zero", constrained("{type: self_collision, smoothing: 0}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].smoothing: got 0 (expected a number in [1e-06, 0.05])"),
    Case("self_collision smoothing 1e300", constrained("{type: self_collision, smoothing: 1.0e+300}"), VALIDATE,
         2, V + "study.yaml:9: constraints[0].smoothing: got 1e+300 (expected a number in [1e-06, 0.05])"),
    Case("self_collision curvature 'yes'", constrained("{type: self_collision, curvature: 'yes'}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].curvature: got 'yes' (expected true or false)"),
    Case("self_collision unknown option", constrained("{type: self_collision, margn: 0.01}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].margn: unknown key 'margn' (did you mean 'margin'?)"),
    Case("self_collision pairs option", constrained("{type: self_collision, pairs: [[hand, torso]]}"), VALIDATE,
         2, V + "study.yaml:9: constraints[0].pairs: unknown key 'pairs' (expected one of: name, enabled, type, "
         "margin, activation, smoothing, curvature, rows, grid_factor)"),
    Case("self_collision margin swept negative", study("sweep: {grid: {constraints.self_collision.margin: "
                                                       "[0.01, -1]}}\n"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].margin: got -1 (expected a number in [0, 1]) (sweep point 2: "
         "constraints.self_collision.margin=-1)"),
    Case("a default family's name taken", constrained("{type: joint_limits, name: self_collision}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].name: 'self_collision' is the name of a constraint every study gets "
         "(expected another name, or list {type: self_collision} to set its options)"),
    Case("constraint type a list", constrained("{type: [ground_clearance]}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].type: unknown constraint type"),
    Case("constraint type a mapping", constrained("{type: {rest_contacts: 1}}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].type: unknown constraint type"),
    Case("ground_clearance contact unknown", constrained("{type: ground_clearance, contacts: [left_fot]}"),
         VALIDATE, 2, V + "study.yaml:9: constraints[0].contacts[0]: unknown contact 'left_fot' for robot "
         "'mini_biped' (did you mean 'left_foot'?)"),
    Case("ground_clearance of the support", constrained("{type: ground_clearance, contacts: [right_foot]}"),
         VALIDATE, 2, V + "study.yaml:9: constraints[0].contacts[0]: contact 'right_foot' is in motion.contacts "
         "(on the ground throughout): ground_clearance is for the contacts that swing"),
    Case("ground_clearance without a swinging contact",
         constrained("{type: ground_clearance, contacts: [left_foot]}", base=DOUBLE), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].contacts[0]: contact 'left_foot' is in motion.contacts"),
    Case("ground_clearance by default without a swinging contact, built", {"study.yaml": DOUBLE}, BUILD, 0, ""),
    Case("ground_clearance contact twice", constrained("{type: ground_clearance, contacts: [left_foot, "
                                                       "left_foot]}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].contacts[1]: contact 'left_foot' is named twice"),
    Case("ground_clearance contacts a string", constrained("{type: ground_clearance, contacts: left_foot}"),
         VALIDATE, 2, V + "study.yaml:9: constraints[0].contacts: got 'left_foot' (expected a list"),
    Case("ground_clearance margin 1000", constrained("{type: ground_clearance, margin: 1000.0}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].margin: got 1000.0 (expected a number in [0, 1])"),
    Case("ground_clearance ramp 2", constrained("{type: ground_clearance, ramp: 2}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].ramp: got 2 (expected a number in [0, 1])"),
    Case("ground_clearance on Talos' support", constrained("{type: ground_clearance, contacts: [left_foot]}",
                                                           base=TALOS), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].contacts[0]: contact 'left_foot' is in motion.contacts"),
    Case("rest_contacts tangential_ratio 2", constrained("{type: rest_contacts, tangential_ratio: 2}"), VALIDATE,
         2, V + "study.yaml:9: constraints[0].tangential_ratio: got 2 (expected a number in [0, 1])"),
    Case("rest_contacts tangential_ratio negative", constrained("{type: rest_contacts, tangential_ratio: -0.1}"),
         VALIDATE, 2, V + "study.yaml:9: constraints[0].tangential_ratio: got -0.1 (expected a number in [0, 1])"),
    Case("rest_contacts cop_margin 1", constrained("{type: rest_contacts, cop_margin: 1}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].cop_margin: got 1 (expected a number >= 0 and < 1)"),
    Case("rest_contacts cop_margin NaN", constrained("{type: rest_contacts, cop_margin: .nan}"), VALIDATE, 2,
         V + "study.yaml:9: constraints[0].cop_margin: got nan"),
    Case("rest_contacts contacts option", constrained("{type: rest_contacts, contacts: [right_foot]}"), VALIDATE,
         2, V + "study.yaml:9: constraints[0].contacts: unknown key 'contacts' (expected one of: name, enabled, "
         "type, tangential_ratio, cop_margin)"),
    Case("rest_contacts without a rest, built",
         {"study.yaml": edit("initial_posture: crouch", "initial_posture: crouch\n  rest_start: false\n"
                             "  rest_end: false") + "constraints: [{type: rest_contacts}]\n"}, BUILD, 0, ""),

    # ---- how many point processes --------------------------------------------------------------
    Case("--workers 1000000", study(), ("run", "study.yaml", "--workers", "1000000"), 2,
         RUN + "--workers: 1000000 point processes at once is more than the limit of "),
    Case("--workers 0", study(), ("run", "study.yaml", "--workers", "0"), 2,
         RUN + "--workers: must be >= 1, got 0"),
    Case("--workers 1000000 before the study is read", {}, ("run", "study.yaml", "--workers", "1000000"), 2,
         RUN + "--workers: 1000000 point processes at once"),
    Case("--dask-local 1000000", study(), ("run", "study.yaml", "--dask-local", "1000000"), 2,
         RUN + "--dask-local: 1000000 point processes at once is more than the limit of "),
    Case("--dask-local 0", study(), ("run", "study.yaml", "--dask-local", "0"), 2,
         RUN + "--dask-local: must be >= 1, got 0"),
    Case("workers limit not a number", study(), ("run", "study.yaml", "--workers", "2"), 2,
         RUN + "MOTIONOPT_MAX_WORKERS_PER_CORE: expected a positive integer, got 'lots'",
         env={"MOTIONOPT_MAX_WORKERS_PER_CORE": "lots"}),

    # ---- robot files --------------------------------------------------------------------------
    Case("robot.yaml name a list", bot("name: mini_biped", "name: [mini_biped]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:4: name: name must be a non-empty string, got a list"),
    Case("robot.yaml urdf missing", bot("urdf: {file: mini_biped.urdf}\n", ""), CHECK_BOT, 2,
         CM + "bot/robot.yaml:4: missing required field 'urdf'"),
    Case("robot.yaml urdf a list", bot("urdf: {file: mini_biped.urdf}", "urdf: [mini_biped.urdf]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:6: urdf: file reference must be a mapping, got list"),
    Case("robot.yaml urdf file a number", bot("urdf: {file: mini_biped.urdf}", "urdf: {file: 7}"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:6: urdf.file: file must be a non-empty string, got 7"),
    Case("robot.yaml urdf file a list", bot("urdf: {file: mini_biped.urdf}", "urdf: {file: [a, b]}"), CHECK_BOT,
         2, CM + "bot/robot.yaml:6: urdf.file: file must be a non-empty string, got a list"),
    Case("robot.yaml urdf distribution a list", bot("urdf: {file: mini_biped.urdf}",
                                                    "urdf: {file: x.urdf, distribution: [a]}"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:6: urdf.distribution: distribution must be a non-empty string, got a list"),
    Case("robot.yaml urdf /dev/zero", bot("urdf: {file: mini_biped.urdf}", "urdf: {file: /dev/zero}"), CHECK_BOT,
         2, CM + "bot/robot.yaml:6: urdf.file: file '/dev/zero' not found next to robot.yaml"),
    Case("robot.yaml urdf unknown key", bot("urdf: {file: mini_biped.urdf}", "urdf: {fiel: mini_biped.urdf}"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:6: urdf.fiel: unknown key 'fiel' (did you mean 'file'?)"),
    Case("URDF truncated", bot(**{"bot/mini_biped.urdf": (MINI / "mini_biped.urdf").read_text()[:3000]}),
         CHECK_BOT, 2, CM + "bot/robot.yaml:6: urdf: cannot parse URDF mini_biped.urdf: Error=XML_ERROR_PARSING"),
    Case("URDF garbage", bot(**{"bot/mini_biped.urdf": "garbage"}), CHECK_BOT, 2,
         CM + "bot/robot.yaml:6: urdf: cannot parse URDF mini_biped.urdf: "),
    Case("URDF binary", bot(**{"bot/mini_biped.urdf": b"\x7fELF\x00\x01\x02\xff" * 64}), CHECK_BOT, 2,
         CM + "bot/robot.yaml:6: urdf: cannot parse URDF mini_biped.urdf: "),
    Case("URDF joint without limits", bot(**{"bot/mini_biped.urdf":
                                             '<robot name="x"><link name="a"/><link name="b"/>'
                                             '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                                             '</joint></robot>'}), CHECK_BOT, 2,
         CM + "bot/robot.yaml:6: urdf: cannot parse URDF mini_biped.urdf: Joint [j] is of type REVOLUTE but it "
         "does not specify limits"),
    Case("URDF joint to a missing link", bot(**{"bot/mini_biped.urdf":
                                                '<robot name="x"><link name="a"/><joint name="j" type="fixed">'
                                                '<parent link="a"/><child link="zz"/></joint></robot>'}), CHECK_BOT, 2,
         CM + "bot/robot.yaml:6: urdf: cannot parse URDF mini_biped.urdf: "),
    Case("URDF of 2 MB under a 1 MB limit", bot(**{"bot/mini_biped.urdf": "<!-- " + "x" * 2_000_000 + " -->"}),
         CHECK_BOT, 2, CM + "bot/robot.yaml:6: urdf: URDF mini_biped.urdf is 2000009 bytes, more than the limit of "
         "1000000 (raise it with MOTIONOPT_MAX_MODEL_BYTES=N)", env={"MOTIONOPT_MAX_MODEL_BYTES": "1000000"}),
    Case("export rate 1e12", {"ref/reference.npz": Special("reference")}, ("export", "ref", "--rate", "1e12"), 2,
         "motionopt export: error: rate: 1e+12 Hz over"),
    Case("export name with a path", {"ref/reference.npz": Special("reference")},
         ("export", "ref", "--name", "../../evil"), 2,
         "motionopt export: error: name: name '../../evil' must be a plain file name"),
    Case("robot.yaml base a list", bot("base: free-flyer", "base: [free-flyer]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:7: base: must be 'free-flyer' or 'fixed', got a list"),
    Case("robot.yaml base unknown", bot("base: free-flyer", "base: floating"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:7: base: must be 'free-flyer' or 'fixed', got 'floating'"),
    Case("SRDF malformed", bot("base: free-flyer", "base: free-flyer\nsrdf: {file: bot.srdf}",
                               **{"bot/bot.srdf": SRDF[:120]}), CHECK_BOT, 2,
         CM + "bot/robot.yaml:8: srdf: cannot read SRDF bot.srdf: "),
    Case("SRDF garbage", bot("base: free-flyer", "base: free-flyer\nsrdf: {file: bot.srdf}",
                             **{"bot/bot.srdf": "\x00\x01garbage"}), CHECK_BOT, 2,
         CM + "bot/robot.yaml:8: srdf: cannot read SRDF bot.srdf: "),
    Case("SRDF missing", bot("base: free-flyer", "base: free-flyer\nsrdf: {file: bot.srdf}"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:8: srdf.file: file 'bot.srdf' not found next to robot.yaml"),
    Case("SRDF a list", bot("base: free-flyer", "base: free-flyer\nsrdf: [bot.srdf]",
                            **{"bot/bot.srdf": SRDF}), CHECK_BOT, 2,
         CM + "bot/robot.yaml:8: srdf: file reference must be a mapping, got list"),
    Case("SRDF posture a list", bot("crouch:\n", "bent: {srdf: [bent]}\n  crouch:\n",
                                    text=None, **{"bot/bot.srdf": SRDF}) | {
        "bot/robot.yaml": edit("crouch:\n", "bent: {srdf: [bent]}\n  crouch:\n",
                               edit("base: free-flyer", "base: free-flyer\nsrdf: {file: bot.srdf}", ROBOT))},
         CHECK_BOT, 2, CM + "bot/robot.yaml:21: postures.bent.srdf: srdf posture name must be a non-empty string, "
         "got a list"),
    Case("SRDF posture unknown", bot(**{"bot/bot.srdf": SRDF}) | {
        "bot/robot.yaml": edit("crouch:\n", "bent: {srdf: bnt}\n  crouch:\n",
                               edit("base: free-flyer", "base: free-flyer\nsrdf: {file: bot.srdf}", ROBOT))},
         CHECK_BOT, 2, CM + "bot/robot.yaml:21: postures.bent.srdf: SRDF has no posture 'bnt'"),
    Case("robot.yaml locked joints a list", bot("locked_joints:\n  gripper: 0.1", "locked_joints: [gripper]"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:8: locked_joints: must be a mapping joint -> value"),
    Case("robot.yaml locked joint a number key", bot("  gripper: 0.1", "  1: 0.1"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:8: locked_joints[1]: unknown joint '1'"),
    Case("robot.yaml locked joint a string", bot("  gripper: 0.1", "  gripper: open"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:9: locked_joints.gripper: expected a number, got 'open'"),
    Case("robot.yaml locked joint out of limits", bot("  gripper: 0.1", "  gripper: 100.0"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:9: locked_joints.gripper: value 100 outside the joint limits"),
    Case("robot.yaml contacts a list", section("contacts", "[left_foot, right_foot]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:10: contacts: must be a mapping contact-name -> {frame, mu, sole}"),
    Case("robot.yaml contact a list", bot("  left_foot:\n    frame: left_sole\n    mu: 0.8\n    sole: {x_neg: 0.06, "
                                          "x_pos: 0.10, y_neg: 0.04, y_pos: 0.04, z_surf: 0.0}\n",
                                          "  left_foot: [left_sole]\n"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:11: contacts.left_foot: contact must be a mapping, got list"),
    Case("robot.yaml contact frame a list", bot("frame: left_sole", "frame: [left_sole]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:12: contacts.left_foot.frame: frame must be a non-empty string, got a list"),
    Case("robot.yaml contact frame unknown", bot("frame: left_sole", "frame: left_sol"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:12: contacts.left_foot.frame: unknown frame 'left_sol' (did you mean 'left_sole'?)"),
    Case("robot.yaml contact mu negative", bot("mu: 0.8", "mu: -0.8"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:13: contacts.left_foot.mu: must be > 0, got -0.8"),
    Case("robot.yaml contact mu NaN", bot("mu: 0.8", "mu: .nan"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:13: contacts.left_foot.mu: expected a finite number, got nan"),
    Case("robot.yaml sole a list", bot("sole: {x_neg: 0.06, x_pos: 0.10, y_neg: 0.04, y_pos: 0.04, z_surf: 0.0}",
                                       "sole: [0.06, 0.1]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:14: contacts.left_foot.sole: sole must be a mapping, got list"),
    Case("robot.yaml sole zero area", bot("sole: {x_neg: 0.06, x_pos: 0.10,", "sole: {x_neg: 0.0, x_pos: 0.0,"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:14: contacts.left_foot.sole: sole rectangle has zero area"),
    Case("robot.yaml actuator types a list", section("actuator_types", "[leg, torso, arm]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:23: actuator_types: must be a mapping type-name -> parameters"),
    Case("robot.yaml actuator type a list", bot("leg:   {K_em: 6.0, R: 0.4, u_d: 2.0, u_v: 0.5}", "leg: [6.0]"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:24: actuator_types.leg: actuator type must be a mapping, got list"),
    Case("robot.yaml joints a list", section("joints", "[left_hip_roll, left_knee]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:27: joints: must be a mapping joint-name -> parameters"),
    Case("robot.yaml joint entry a list", bot("left_hip_roll:     {type: leg}", "left_hip_roll: [leg]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:28: joints.left_hip_roll: joint entry must be a mapping, got list"),
    Case("robot.yaml joint type a list", bot("left_hip_roll:     {type: leg}", "left_hip_roll: {type: [leg]}"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:28: joints.left_hip_roll.type: unknown actuator type '['leg']'"),
    Case("robot.yaml joint type unknown", bot("left_hip_roll:     {type: leg}", "left_hip_roll: {type: lg}"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:28: joints.left_hip_roll.type: unknown actuator type 'lg' (did you "
         "mean 'leg'?)"),
    Case("robot.yaml joint K_em zero", bot("left_hip_roll:     {type: leg}", "left_hip_roll: {type: leg, K_em: 0}"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:28: joints.left_hip_roll.K_em: must be > 0, got 0"),
    Case("robot.yaml joint unknown parameter", bot("left_hip_roll:     {type: leg}",
                                                   "left_hip_roll: {type: leg, Kem: 2}"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:28: joints.left_hip_roll.Kem: unknown key 'Kem' (did you mean 'K_em'?)"),
    Case("robot.yaml joint unknown", bot("left_hip_roll:     {type: leg}",
                                         "left_hip_roll:     {type: leg}\n  left_hip_yaw: {type: leg}"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:29: joints.left_hip_yaw: joint 'left_hip_yaw' is not an actuated joint of the model"),
    Case("robot.yaml postures a list", section("postures", "[crouch]"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:19: postures: must be a mapping posture-name -> {srdf: NAME} or {joints: ...}"),
    Case("robot.yaml posture a list", bot("  crouch:\n    joints: {left_hip_pitch: -0.4, left_knee: 0.8, "
                                          "left_ankle_pitch: -0.4,\n             right_hip_pitch: -0.4, right_knee: "
                                          "0.8, right_ankle_pitch: -0.4}\n", "  crouch: [0.1]\n"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:20: postures.crouch: posture must be a mapping, got list"),
    Case("robot.yaml posture joints a list", bot("    joints: {left_hip_pitch: -0.4, left_knee: 0.8, "
                                                 "left_ankle_pitch: -0.4,\n             right_hip_pitch: -0.4, "
                                                 "right_knee: 0.8, right_ankle_pitch: -0.4}\n",
                                                 "    joints: [left_knee]\n"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:21: postures.crouch.joints: must be a mapping joint -> value [rad or m], got a list"),
    Case("robot.yaml posture joint unknown", bot("left_knee: 0.8, left_ankle_pitch", "left_kne: 0.8, left_ankle_pitch"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:21: postures.crouch.joints.left_kne: unknown joint 'left_kne' (did you "
         "mean 'left_knee'?)"),
    Case("robot.yaml posture joint a string", bot("left_knee: 0.8, left_ankle_pitch", "left_knee: bent, left_ankle_pitch"),
         CHECK_BOT, 2, CM + "bot/robot.yaml:21: postures.crouch.joints.left_knee: expected a number, got 'bent'"),
    Case("robot.yaml alias bomb", bot(text=ROBOT + "description_extra:\n" + bomb(indent="  ")), CHECK_BOT, 2,
         CM + f"bot/robot.yaml:{len(ROBOT.splitlines()) + 6}: more than 50000 values once aliases are expanded",
         isolated=True),
    Case("robot.yaml !!set", bot("description: test", "description: !!set {a} #"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:5: tag '!!set' is not plain data"),
    Case("robot.yaml deep nesting", bot("description: test", "description: " + nested(5000) + " #"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:5: nested more than 64 levels deep", isolated=True),
    Case("robot.yaml a list", bot(text="- name: mini_biped\n"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:1: robot file must be a mapping, got list"),
    Case("robot.yaml empty", bot(text=""), CHECK_BOT, 2, CM + "bot/robot.yaml: missing required field 'name'"),
    Case("robot.yaml /dev/zero", bot() | {"bot/robot.yaml": Special("/dev/zero")}, CHECK_BOT, 2,
         CM + "unknown robot 'bot': no robot.yaml found", isolated=True),
    Case("robot.yaml complex key", bot("description: test", "? [a, b]\n: 1\ndescription: test"), CHECK_BOT, 2,
         CM + "bot/robot.yaml:5: a list or mapping used as a mapping key"),
    Case("robot used by a study, broken URDF", bot(**{"bot/mini_biped.urdf": "garbage",
                                                      "study.yaml": edit("robot: mini_biped", "robot: bot")}),
         VALIDATE, 2, V + "{d}/bot/robot.yaml:6: urdf: cannot parse URDF mini_biped.urdf: "),
    Case("robot used by a study, bad posture", bot("left_knee: 0.8, left_ankle_pitch", "left_knee: [0.8], "
                                                   "left_ankle_pitch", **{"study.yaml": edit("robot: mini_biped",
                                                                                             "robot: bot")}),
         VALIDATE, 2, V + "{d}/bot/robot.yaml:21: postures.crouch.joints.left_knee: expected a number, got [0.8]"),
]
