"""Physical nonsense in a robot model is a clear error before a world is built: each
names the file, the element and the value (issue #22). The packaged model loads."""

import json
import re
import shutil

import pytest

import evohum
from evohum.physics.model import default_model_path

URDF = (default_model_path().parent / "hoap1.urdf").read_text()
FOREARM_BOX = ('<collision name="right_forearm_box">\n      <origin xyz="0.055 0 0" rpy="0 0 0"/>\n'
               '      <geometry><box size="0.11 0.036 0.036"/></geometry>')
FOREARM_VISUAL = ('<visual name="right_forearm_box">\n      <origin xyz="0.055 0 0" rpy="0 0 0"/>')
FOREARM_INERTIAL = ('<mass value="0.121"/>\n      <inertia ixx="2.614e-05" ixy="0" ixz="0" iyy="0.0001351" iyz="0" '
                    'izz="0.0001351"/>')
ELBOW = ('<origin xyz="0.115 0 0" rpy="0 0 0"/>\n    <axis xyz="0 1 0"/>\n'
         '    <limit lower="-1.570796" upper="0.017453" effort="3" velocity="5"/>')
for fragment in (FOREARM_BOX, FOREARM_VISUAL, FOREARM_INERTIAL, ELBOW):
    assert URDF.find(fragment) < URDF.find("left_hip_yaw_link"), fragment  # the right arm comes first


def _load(tmp_path, urdf_text):
    path = tmp_path / "robot.urdf"
    path.write_text(urdf_text)
    companion = json.loads(default_model_path().read_text())
    companion["urdf"] = "robot.urdf"
    (tmp_path / "robot.json").write_text(json.dumps(companion))
    return evohum.load_model(tmp_path / "robot.json"), path


CASES = [
    # (what, original fragment, replacement, the element named, the value named). urdfdom
    # refuses a number it cannot read (nan, inf) in its own words, which evohum passes on
    # (it used to drop such a <collision> or <visual> and go on); evohum checks the rest.
    ("a forearm box at z = 1e30 m", FOREARM_BOX, FOREARM_BOX.replace('xyz="0.055 0 0"', 'xyz="0.055 0 1e30"'),
     "<collision name='right_forearm_box'> <origin>", "xyz z = 1e+30"),
    ("an inf collision coordinate", FOREARM_BOX, FOREARM_BOX.replace('xyz="0.055 0 0"', 'xyz="inf 0 0"'),
     "collision element for Link [right_forearm]", "[inf]"),
    ("a -inf collision coordinate", FOREARM_BOX, FOREARM_BOX.replace('xyz="0.055 0 0"', 'xyz="0.055 -inf 0"'),
     "collision element for Link [right_forearm]", "[-inf]"),
    ("a nan collision coordinate", FOREARM_BOX, FOREARM_BOX.replace('xyz="0.055 0 0"', 'xyz="0.055 0 nan"'),
     "collision element for Link [right_forearm]", "[nan]"),
    ("a nan collision angle", FOREARM_BOX, FOREARM_BOX.replace('rpy="0 0 0"', 'rpy="0 nan 0"'),
     "collision element for Link [right_forearm]", "[nan]"),
    ("an inf collision angle", FOREARM_BOX, FOREARM_BOX.replace('rpy="0 0 0"', 'rpy="inf 0 0"'),
     "collision element for Link [right_forearm]", "[inf]"),
    ("a nan visual coordinate", FOREARM_VISUAL, FOREARM_VISUAL.replace('xyz="0.055 0 0"', 'xyz="nan 0 0"'),
     "visual element for Link [right_forearm]", "[nan]"),
    ("an inf visual angle", FOREARM_VISUAL, FOREARM_VISUAL.replace('rpy="0 0 0"', 'rpy="0 0 -inf"'),
     "visual element for Link [right_forearm]", "[-inf]"),
    ("a nan box size", FOREARM_BOX, FOREARM_BOX.replace('size="0.11 0.036 0.036"', 'size="0.11 nan 0.036"'),
     "collision element for Link [right_forearm]", "[nan]"),
    ("a 1 km box", FOREARM_BOX, FOREARM_BOX.replace('size="0.11 0.036 0.036"', 'size="1000 0.036 0.036"'),
     "<collision name='right_forearm_box'> <box>", "size x = 1000 is outside a robot's scale (|value| <= 100 m)"),
    ("a zero mass", FOREARM_INERTIAL, FOREARM_INERTIAL.replace('value="0.121"', 'value="0"'),
     "link 'right_forearm' <inertial>", "mass = 0 should be a finite number > 0 kg"),
    ("a negative mass", FOREARM_INERTIAL, FOREARM_INERTIAL.replace('value="0.121"', 'value="-0.5"'),
     "link 'right_forearm' <inertial>", "mass = -0.5"),
    ("a nan mass", FOREARM_INERTIAL, FOREARM_INERTIAL.replace('value="0.121"', 'value="nan"'),
     "inertial element for Link [right_forearm]", "mass [nan] is not a float"),
    ("a 1e9 kg link", FOREARM_INERTIAL, FOREARM_INERTIAL.replace('value="0.121"', 'value="1e9"'),
     "link 'right_forearm' <inertial>", "mass = 1e+09 is outside a robot's scale (<= 10000 kg)"),
    ("a non-positive-definite inertia", FOREARM_INERTIAL, FOREARM_INERTIAL.replace('ixx="2.614e-05"', 'ixx="-1e-4"'),
     "link 'right_forearm' <inertia>", "not positive definite"),
    ("an inertia violating the triangle inequality", FOREARM_INERTIAL,
     FOREARM_INERTIAL.replace('ixx="2.614e-05"', 'ixx="0.01"'), "link 'right_forearm' <inertia>",
     "triangle inequality or is degenerate"),
    ("a degenerate inertia (found by the urdf fuzz target)", FOREARM_INERTIAL,
     FOREARM_INERTIAL.replace('iyy="0.0001351"', 'iyy="1.351e-24"').replace('izz="0.0001351"', 'izz="2.614e-05"'),
     "link 'right_forearm' <inertia>", "smallest moment < 1e-06 x the largest"),
    ("an inf inertia", FOREARM_INERTIAL, FOREARM_INERTIAL.replace('iyy="0.0001351"', 'iyy="inf"'),
     "inertial element for Link [right_forearm]", "inertia element iyy is not a valid double"),
    ("a zero joint axis", ELBOW, ELBOW.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'),
     "joint 'right_elbow' <axis>", "zero axis (xyz = 0 0 0)"),
    ("a nan joint axis", ELBOW, ELBOW.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 nan 0"/>'),
     "axis element for joint [right_elbow]", "[nan]"),
    ("lower above upper", ELBOW, ELBOW.replace('lower="-1.570796"', 'lower="0.5"'),
     "joint 'right_elbow' <limit>", "lower > upper (lower = 0.5, upper = 0.017453"),
    ("a nan limit", ELBOW, ELBOW.replace('upper="0.017453"', 'upper="nan"'),
     "limit element for joint [right_elbow]", "upper value (nan)"),
    ("an inf effort", ELBOW, ELBOW.replace('effort="3"', 'effort="inf"'),
     "limit element for joint [right_elbow]", "effort value (inf)"),
    ("a nan joint origin", ELBOW, ELBOW.replace('<origin xyz="0.115 0 0"', '<origin xyz="0.115 nan 0"'),
     "origin element for joint [right_elbow]", "[nan]"),
    ("a joint origin 1 km away", ELBOW, ELBOW.replace('<origin xyz="0.115 0 0"', '<origin xyz="1000 0 0"'),
     "joint 'right_elbow' <origin>", "xyz x = 1000 is outside a robot's scale"),
]


@pytest.mark.parametrize("what, old, new, element, value", CASES, ids=[c[0] for c in CASES])
def test_physical_nonsense_is_refused_naming_the_file_element_and_value(tmp_path, what, old, new, element, value):
    with pytest.raises(ValueError) as info:
        _load(tmp_path, URDF.replace(old, new, 1))
    message = str(info.value)
    assert str(tmp_path / "robot.urdf") in message, message
    assert element in message, message
    assert value in message, message
    assert "\n" not in message


def test_a_link_tree_with_a_loop_two_roots_or_a_missing_link_is_refused(tmp_path):
    loop = URDF.replace('<child link="right_forearm"/>', '<child link="torso"/>', 1)
    with pytest.raises(ValueError, match=re.escape(f"'{tmp_path / 'robot.urdf'}': link '") + ".*is not reached from "
                       "the root link 'right_forearm' .*loop"):
        _load(tmp_path, loop)
    two_roots = URDF.replace("</robot>", '<link name="stray"><inertial><mass value="1"/>'
                             '<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link></robot>')
    with pytest.raises(ValueError, match="robot.urdf' is not a valid URDF: .*root"):
        _load(tmp_path, two_roots)
    missing = URDF.replace('<child link="right_forearm"/>', '<child link="right_forarm"/>', 1)
    with pytest.raises(ValueError, match="robot.urdf' is not a valid URDF: .*right_forarm"):
        _load(tmp_path, missing)


def test_the_packaged_model_and_a_copy_of_it_load_alike(tmp_path):
    model, _ = _load(tmp_path, URDF)
    packaged = evohum.load_model()
    assert model.joint_names == packaged.joint_names and model.total_mass == packaged.total_mass
    shutil.rmtree(tmp_path)
