"""Gripper files: the shipped ones reproduce the hard-coded robots, the validator names file and field."""

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import fracgrasp.robots.grippers as gr
import fracgrasp.robots.models as rb
import fracgrasp.robots.robotiq as rq
from fracgrasp.core.validation import PlausibilityWarning
from fracgrasp.crop.models import GRIPPER_FORCE_LIMITS_N
from fracgrasp.robots.lwr_urdf import lwr_urdf_path

OPENINGS = (0.0, 0.004, 0.017, 0.03)


def _same_hand(robot_file, robot_code):
    assert robot_file.finger_joints == robot_code.finger_joints
    assert robot_file.contact_frames == robot_code.contact_frames
    assert robot_file.arm_joints == robot_code.arm_joints
    np.testing.assert_array_equal(robot_file.transmission, robot_code.transmission)
    np.testing.assert_allclose(robot_file.ready_arm, robot_code.ready_arm, atol=1e-15)
    fv = robot_code.finger_v_indices
    np.testing.assert_array_equal(
        np.asarray(robot_file.model.effortLimit)[robot_file.finger_v_indices],
        np.asarray(robot_code.model.effortLimit)[fv],
    )
    np.testing.assert_array_equal(robot_file.arm_effort_limits, robot_code.arm_effort_limits)
    for opening in OPENINGS:
        q = rb.neutral_configuration(robot_code, opening, ready=True)
        for ref in ("contact", "world"):
            np.testing.assert_allclose(
                rb.hand_jacobian(robot_file, q, reference=ref),
                rb.hand_jacobian(robot_code, q, reference=ref),
                atol=1e-12,
            )
        np.testing.assert_allclose(
            rb.frame_placement(robot_file, q, robot_file.grasp_frame).homogeneous,
            rb.frame_placement(robot_code, q, robot_code.grasp_frame).homogeneous,
            atol=1e-12,
        )


def test_crs_file_gives_the_hard_coded_lwr_J_T_and_limits():
    spec = gr.load_gripper("crs")
    _same_hand(gr.gripper_robot(spec), rb.load_lwr())
    assert spec.force_limit_N == GRIPPER_FORCE_LIMITS_N["crs"]
    J, T = gr.hand_matrices(spec, 0.01)
    assert (J.T.round(9) + 0.0).tolist() == [[0, 0, 0, -1, 0, 0], [1, 0, 0, 0, 0, 0]]
    assert T.ravel().tolist() == [1.0, -1.0]


def test_panda_file_gives_the_hard_coded_panda_J_T_and_limits(panda_robot):
    spec = gr.load_gripper("panda")
    _same_hand(gr.gripper_robot(spec), panda_robot)
    assert spec.force_limit_N == GRIPPER_FORCE_LIMITS_N["panda"] == 70.0


def test_robotiq_urdf_shipped_equals_generator():
    assert (gr.GRIPPERS / "robotiq_2f85.urdf").read_text() == rq.robotiq_2f85_urdf()


def test_robotiq_stroke_and_forces_are_the_datasheet_values():
    spec = gr.validate_gripper_file("robotiq_2f85")
    robot = gr.gripper_robot(spec)
    hi = robot.model.upperPositionLimit[robot.joint_q_index("robotiq_finger_left_joint")]
    q = rb.neutral_configuration(robot, hi, ready=True)
    p1, p2 = rb.contact_positions(robot, q)
    assert math.isclose(np.linalg.norm(p1 - p2), 0.085, rel_tol=1e-12)
    assert (spec.force_limit_N, spec.min_force_N, spec.stroke_m) == (235.0, 20.0, 0.085)
    assert robot.transmission.ravel().tolist() == [1.0, 1.0]
    # every value cites a published source by its URL, or says it is an estimate
    for key, (_, src) in rq.ROBOTIQ_2F85.items():
        assert src.startswith("estimate:") or "https://" in src, key
    for key in ("stroke_m", "max_force_N", "min_force_N", "max_speed_m_s"):
        assert rq.MANUAL_URL in rq.ROBOTIQ_2F85[key][1], key
    for key in ("stroke_m", "force_limit_per_finger_N", "min_force_per_finger_N", "closing_speed"):
        assert rq.MANUAL_URL in spec.sources[key], key


def test_robotiq_pads_are_the_inner_faces_of_its_finger_boxes():
    """A sphere of radius = opening at the grasp centre just touches both fingers' collision boxes."""
    import coal

    opening = 0.012
    geo = gr.gripper_geometry("robotiq_2f85", opening)
    fingers = [k for k, g in enumerate(geo.groups) if g == "fingers"]
    assert len(fingers) == 2
    for r, expected in ((opening, 0.0), (0.005, opening - 0.005)):
        for k in fingers:
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            M = geo.placements[k]
            tf = coal.Transform3s(M.rotation, M.translation)
            d = coal.distance(coal.Sphere(r), coal.Transform3s(), geo.shapes[k], tf, req, res)
            assert abs(d - expected) < 1e-9


def test_gripper_geometry_has_fingers_palm_and_flange():
    for name in ("crs", "panda", "robotiq_2f85"):
        geo = gr.gripper_geometry(name, 0.01)
        assert set(geo.groups) == {"fingers", "palm", "flange"}, name


def _write(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load((gr.GRIPPERS / "crs.yaml").read_text())
    data["model"]["urdf"] = str(lwr_urdf_path())
    edit(data)
    p = tmp_path / "mine.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    "field, edit",
    [
        ("name", lambda d: d.pop("name")),
        ("finger_joints", lambda d: d.update(finger_joints="crs_finger_left_joint")),
        (
            "finger_joints",
            lambda d: d.update(finger_joints=["crs_finger_left_joint", "no_such_joint"]),
        ),
        (
            "limits.force_limit_per_finger_N",
            lambda d: d["limits"].update(force_limit_per_finger_N=-5.0),
        ),
        ("limits.stroke_m", lambda d: d["limits"].update(stroke_m="wide")),
        ("contact_frames", lambda d: d.update(contact_frames=["crs_contact_right", "nowhere"])),
        ("collision.palm", lambda d: d["collision"].update(palm=["crs_grasp_frame"])),
        ("model", lambda d: d.update(model={})),
    ],
)
def test_bad_gripper_file_names_the_file_and_the_field(tmp_path, field, edit):
    p = _write(tmp_path, edit)
    with pytest.raises(gr.GripperFileError) as info:
        gr.validate_gripper_file(p)
    assert info.value.field == field
    assert str(p) in str(info.value) and field in str(info.value)


def test_unknown_gripper_name_lists_the_known_ones():
    with pytest.raises(ValueError, match="robotiq_2f85"):
        gr.gripper_path("no_such_gripper")


def test_gripper_cell_validator_accepts_names_and_paths_and_words_errors(tmp_path):
    gr.check_gripper_cell("robotiq_2f85")
    gr.check_gripper_cell(str(gr.GRIPPERS / "panda.yaml"))
    with pytest.raises(ValueError, match="known"):
        gr.check_gripper_cell("no_such_gripper")
    p = _write(tmp_path, lambda d: d["limits"].update(force_limit_per_finger_N=-1))
    with pytest.raises(ValueError, match=r"mine\.yaml: field 'limits\.force_limit_per_finger_N'"):
        gr.check_gripper_cell(str(p))


# -- issue 20: the gripper file's schema ------------------------------------------------


def _crs_text(tmp_path: Path, old: str = "", new: str = "", name: str = "mine.yaml") -> Path:
    """The shipped crs.yaml with one line replaced (its URDF made absolute), written to tmp_path."""
    text = (gr.GRIPPERS / "crs.yaml").read_text()
    text = text.replace("../robots/kuka_lwr4_crs_gripper.urdf", str(lwr_urdf_path()))
    if old:
        assert old in text
        text = text.replace(old, new)
    p = tmp_path / name
    p.write_text(text)
    return p


def _line_of(path: Path, needle: str) -> int:
    """1-based line of the first line holding ``needle``, found in the text (not by the loader)."""
    return next(n for n, ln in enumerate(path.read_text().splitlines(), 1) if needle in ln)


@pytest.mark.parametrize(
    "old, new, field, wanted",
    [
        (
            "  force_limit_per_finger_N: null",
            "  force_limit_N: 235",
            "limits.force_limit_N",
            "force_limit_per_finger_N",
        ),
        (
            "collision:",
            "fingertip_torsion: 0.002\ncollision:",
            "fingertip_torsion",
            "fingertip_torsion_m",
        ),
        ("  palm: [crs_gripper_base]", "  palms: [crs_gripper_base]", "collision.palms", "palm"),
    ],
)
def test_unknown_gripper_key_is_refused_with_did_you_mean_and_its_line(
    tmp_path, old, new, field, wanted
):
    """The typo used to be accepted (and the 235 N limit silently lost)."""
    p = _crs_text(tmp_path, old, new)
    with pytest.raises(gr.GripperFileError) as info:
        gr.load_gripper(p)
    e = info.value
    assert e.field == field and e.line == _line_of(p, new.split("\n")[0].strip())
    assert str(p) in str(e) and f"did you mean {wanted!r}" in str(e)


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("  stroke_m: 0.1", "  stroke_m: 85", "limits.stroke_m"),
        ("collision:", "fingertip_torsion_m: 1.0e+9\ncollision:", "fingertip_torsion_m"),
        (
            "  min_force_per_finger_N: 0",
            "  min_force_per_finger_N: 2.0e+6",
            "limits.min_force_per_finger_N",
        ),
    ],
)
def test_a_gripper_value_that_cannot_be_right_is_an_error(tmp_path, old, new, field):
    p = _crs_text(tmp_path, old, new)
    with pytest.raises(gr.GripperFileError) as info:
        gr.load_gripper(p)
    assert info.value.field == field and info.value.line == _line_of(p, new.split("\n")[0].strip())
    assert "cannot be right for a gripper" in str(info.value)


def test_an_unusual_gripper_value_warns_with_file_line_and_field(tmp_path):
    p = _crs_text(tmp_path, "  stroke_m: 0.1", "  stroke_m: 0.5")
    with pytest.warns(PlausibilityWarning, match=r"field 'limits\.stroke_m' \(line \d+\): 0\.5 m"):
        spec = gr.load_gripper(p)
    assert spec.stroke_m == 0.5


def test_shipped_grippers_load_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("crs", "panda", "robotiq_2f85"):
            gr.validate_gripper_file(name)


def test_a_bool_is_not_a_number_in_a_gripper_file(tmp_path):
    p = _crs_text(tmp_path, "  stroke_m: 0.1", "  stroke_m: true")
    with pytest.raises(gr.GripperFileError) as info:
        gr.load_gripper(p)
    assert info.value.field == "limits.stroke_m" and "True" in str(info.value)


def test_a_gripper_path_that_is_a_folder_is_a_row_error_not_a_crash(tmp_path):
    with pytest.raises(gr.GripperFileError, match="is a folder") as info:
        gr.load_gripper(tmp_path)
    assert str(tmp_path) in str(info.value)
    with pytest.raises(
        ValueError, match="is a folder"
    ):  # the crop row's check: fails that row only
        gr.check_gripper_cell(str(tmp_path))


def test_a_gripper_file_with_many_aliases_is_refused_before_any_expansion(tmp_path):
    """A 'billion laughs' under sources: 9 levels of 9 aliases would expand to 9^9 strings."""
    levels = ["  a0: &a0 [" + ", ".join(['"lol"'] * 9) + "]"]
    levels += [f"  a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, 9)]
    p = _crs_text(tmp_path, "sources:\n", "sources:\n" + "\n".join(levels) + "\n")
    with pytest.raises(gr.GripperFileError, match="aliases") as info:
        gr.load_gripper(p)
    assert info.value.line is not None and str(p) in str(info.value)


def test_a_gripper_file_above_the_size_cap_is_refused_unread(tmp_path):
    from fracgrasp.core.schema import MAX_FILE_BYTES

    p = _crs_text(tmp_path)
    with p.open("a") as fh:
        fh.write("# padding\n" * (MAX_FILE_BYTES // 10 + 1))
    with pytest.raises(gr.GripperFileError, match="bytes, above") as info:
        gr.load_gripper(p)
    assert info.value.field == "<file>"


def test_a_latin1_gripper_file_names_the_file_and_the_line(tmp_path):
    p = _crs_text(tmp_path)
    text = p.read_text().replace("description: CRS planar", "description: CRS café planar")
    byte = next(f"0x{b:02x}" for b in text.encode("latin-1") if b > 127)
    p.write_bytes(text.encode("latin-1"))
    with pytest.raises(gr.GripperFileError) as info:
        gr.load_gripper(p)
    line = next(n for n, ln in enumerate(text.splitlines(), 1) if not ln.isascii())
    assert info.value.line == line and str(p) in str(info.value) and byte in str(info.value)


def test_a_gripper_whose_least_force_exceeds_the_limit_is_worded():
    """The Robotiq 2F-85 holds at least 20 N per finger: above a 10 N bruise limit (the plum)."""
    spec = gr.load_gripper("robotiq_2f85")
    assert spec.min_force_N == 20.0
    text = gr.min_force_warning(spec, 10.0)
    assert "at least 20 N per finger" in text and "bruise_limit_N = 10 N" in text
    assert gr.min_force_warning(spec, 20.0) is None  # equal: it can hold 20 N
    assert "gripper_force_limit_N = 15 N" in gr.min_force_warning(spec, 30.0, 15.0)
    assert gr.min_force_warning(gr.load_gripper("crs"), 0.5) is None  # holds any squeeze


def test_a_urdf_that_is_not_one_is_the_files_error(tmp_path):
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'></robot>")
    p = _crs_text(tmp_path)
    p.write_text(p.read_text().replace(str(lwr_urdf_path()), str(bad)))
    with pytest.raises(gr.GripperFileError, match="the model cannot be built") as info:
        gr.validate_gripper_file(p)
    assert info.value.field == "model.urdf"
    with pytest.raises(ValueError, match="cannot be built"):  # the crop row's check: that row only
        gr.check_gripper_cell(str(p))


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("  palm: [crs_gripper_base]", "  palm: [crs_grasp_frame]", "collision.palm"),
        ("  flange_frame: lwr_flange", "  flange_frame: no_such_flange", "flange_frame"),
        ("grasp_frame: crs_grasp_frame", "grasp_frame: nowhere", "grasp_frame"),
    ],
)
def test_a_name_not_in_the_model_gives_its_line(tmp_path, old, new, field):
    p = _crs_text(tmp_path, old, new)
    with pytest.raises(gr.GripperFileError, match="not in the model|no collision geometry") as info:
        gr.validate_gripper_file(p)
    assert info.value.field == field and info.value.line == _line_of(p, new.strip())


def _schema_keys(model):
    """The keys a schema allows as the README's table lists them: a section's keys dotted, one
    level deep (``limits.stroke_m``); a list of mappings or a deeper mapping by its own key."""
    import typing

    from pydantic import BaseModel

    out = set()
    for name, f in model.model_fields.items():
        listed = typing.get_origin(f.annotation) is list
        section = [
            a
            for a in (f.annotation, *typing.get_args(f.annotation))
            if not listed and isinstance(a, type) and issubclass(a, BaseModel)
        ]
        out |= {f"{name}.{k}" for k in section[0].model_fields} if section else {name}
    return out


def test_the_readme_table_lists_exactly_the_schemas_keys():
    import re

    from fracgrasp.core import paths
    from fracgrasp.scene.plant import SceneFile

    for readme, model in (
        (paths.DATA / "grippers" / "README.md", gr.GripperFile),
        (paths.DATA / "scenes" / "README.md", SceneFile),
    ):
        rows = [ln for ln in readme.read_text().splitlines() if ln.startswith("| `")]
        listed = set()
        for row in rows:
            cell = row.split("|")[1]
            names = re.findall(r"`([A-Za-z0-9_.]+)(?:\[\])?`", cell)
            stem = names[0].rsplit(".", 1)[0] if "." in names[0] else ""
            # "`peduncle.start_mm`, `.end_mm`": a leading dot continues the first name's section
            listed |= {stem + n if n.startswith(".") else n for n in names}
        assert listed == _schema_keys(model), readme.name
