"""Bad scenarios: one clear message naming the field, from the API and the command line."""

import numpy as np
import pytest

from stc_drake.config.loading import load_scenario
from stc_drake.config.scenario import Scenario
from stc_drake.errors import ScenarioError, ScenarioNotice
from stc_drake.robots.synthetic import ACCELERATION, joint_limit, reference_model, write_model
from stc_drake.simulation.diagram import build_diagram
from stc_drake.tools import cli

BAD_FILES = [  # (YAML text, words the message must contain)
    ("controller:\n  stability_wieght: 0.1\n", ["controller.stability_wieght", "stability_weight"]),
    ("initial_heading: 90\n", ["initial_heading", "initial_heading_deg"]),
    ("path: {duration: ten}\n", ["path.duration", "number"]),
    ("path: {displacement: 0.5}\n", ["path.displacement", "list"]),
    ("path: {displacement: [0.5, 0]}\n", ["path.displacement", "3"]),
    ("initial_arm_deg: [1, 2]\n", ["initial_arm_deg", "3 entries"]),
    ("initial_base_position: [0, 0, 0]\n", ["initial_base_position", "2 entries"]),
    ("controller: {enforce_stc: 1}\n", ["controller.enforce_stc", "true or false"]),
    ("path: {lift: .nan}\n", ["path.lift", "finite"]),
    ("controller: {period: .inf}\n", ["controller.period", "finite"]),
    ("controller: {period: 0}\n", ["controller.period", "positive"]),
    ("path: {duration: -1}\n", ["path.duration", "positive"]),
    ("log_period: 0\n", ["log_period", "positive"]),
    ("controller: {acceleration_scale: [1, 1, 1.2, 1, 1]}\n", ["controller.acceleration_scale", "(0, 1]"]),
    ("controller: {acceleration_scale: [1, 1, 0, 1, 1]}\n", ["controller.acceleration_scale", "(0, 1]"]),
    ("controller: {acceleration_scale: [1, 1]}\n", ["controller.acceleration_scale", "5 entries"]),
    ("robot: {support_polygon: [[0.07, 0.12, -0.1], [-0.14, 0, -0.1], [0.07, -0.12, -0.1]]}\n",
     ["robot.support_polygon", "counter-clockwise"]),
    ("robot: {support_polygon: [[0, 0, -0.1], [0.1, 0, -0.1], [0.2, 0, -0.1]]}\n",
     ["robot.support_polygon", "convex"]),
    ("robot: {support_polygon: [[0.07, -0.12, -0.1], [-0.14, 0, -0.1]]}\n",
     ["robot.support_polygon", "at least 3"]),
    ("robot: {support_polygon: [[0.07, -0.12, -0.1], [-0.14, 0, -0.2], [0.07, 0.12, -0.1]]}\n",
     ["robot.support_polygon", "one height"]),
    ("robot: {support_polygon: [[0.07, -0.12], [-0.14, 0], [0.07, 0.12]]}\n",
     ["robot.support_polygon", "3 coordinates"]),
    ("robot: {wheel_radius: 0}\n", ["robot.wheel_radius", "0 m", "the model's wheels give 0.05 m"]),
    ("robot: {half_track: 0.15}\n", ["robot.half_track", "0.15 m", "the model's wheels give 0.12 m"]),
    ("robot: {arm_joints: [arm_joint_1, arm_joint_two, arm_joint_3]}\n",
     ["robot.arm_joints", "arm_joint_two", "arm_joint_2"]),
    ("robot: {end_effector_frame: gripper}\n", ["robot.end_effector_frame", "gripper", "end_effector"]),
    ("robot: {base_body: chassis}\n", ["robot.base_body", "chassis", "base_link"]),
    ("robot: {wheel_joints: [left_wheel_joint]}\n", ["robot.wheel_joints", "left and the right"]),
    ("initial_arm_deg: [0, 95, 0]\n", ["initial_arm_deg", "arm_joint_2", "95"]),
    ("monitor: {replan_margin: .inf}\n", ["monitor.replan_margin", "finite"]),
    ("model_url: package://stc_drake/missing.urdf\n", ["model_url", "missing.urdf"]),
    ("controller: [1, 2\n", ["not valid YAML"]),
    ("- 1\n- 2\n", ["mapping"]),
    ("controller: {traction: {friction: -0.1}}\n", ["controller.traction.friction", "(0, 2]"]),
    ("controller: {traction: {friction: 2.5}}\n", ["controller.traction.friction", "(0, 2]"]),
    ("controller: {traction: {friction: 0}}\n", ["controller.traction.friction", "(0, 2]"]),
    ("controller: {traction: {grip: 0.5}}\n", ["controller.traction.grip", "friction"]),
    ("controller: {traction: {load_sharing: equal}}\n", ["controller.traction.load_sharing", "free, stiff"]),
    ("controller: {min_support_force: -1}\n", ["controller.min_support_force", "≥ 0"]),
    ("controller: {torque_reserve: 1}\n", ["controller.torque_reserve", "[0, 1)"]),
    ("controller: {period: 20}\n", ["controller.period must be below the brake's time constant", "got 20 s"]),
    ("controller: {braking_time: 0.01}\n", ["controller.braking_time must exceed the control period"]),
    ("controller: {solver: gurobi}\n", ["controller.solver", "daqp, osqp", "gurobi"]),
    ("controller: {uncertainty: {payload_mass: -0.5}}\n", ["controller.uncertainty.payload_mass", "≥ 0"]),
    ("controller: {uncertainty: {centre_of_mass: -0.01}}\n", ["controller.uncertainty.centre_of_mass", "≥ 0"]),
    ("controller: {uncertainty: {mass_scale: 1.0}}\n", ["controller.uncertainty.mass_scale", "below 1"]),
    ("controller: {uncertainty: {push_force: -5}}\n", ["controller.uncertainty.push_force", "≥ 0"]),
    ("controller: {uncertainty: {push: {force: 20}}}\n", ["controller.uncertainty.push", "force and a duration"]),
    ("controller: {uncertainty: {push: {force: 20, duration: -0.1}}}\n", ["controller.uncertainty.push.duration"]),
    ("controller: {recovery: {tilt_deg: 0.2}}\n", ["controller.recovery.resume_tilt_deg", "below tilt_deg"]),
    ("controller: {recovery: {resume_rate_deg_s: 0}}\n", ["controller.recovery.resume_rate_deg_s", "> 0"]),
    ("simulation: {faults: {imu_noise: {tilt_deg: -1}}}\n", ["simulation.faults.imu_noise.tilt_deg", "≥ 0"]),
    ("robot: {effort_limits: {arm_joint_2: 0}}\n", ["robot.effort_limits.arm_joint_2", "positive"]),
    ("robot: {effort_limits: {arm_joint_2: -3}}\n", ["robot.effort_limits.arm_joint_2", "positive"]),
    ("robot: {effort_limits: {arm_joint_9: 3}}\n", ["robot.effort_limits.arm_joint_9", "not a wheel or arm joint"]),
]


@pytest.mark.slow
@pytest.mark.parametrize("text, words", BAD_FILES)
def test_bad_scenario_file_is_rejected_with_the_field_named(tmp_path, text, words, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as api_error:
        build_diagram(load_scenario(path))
    message = str(api_error.value)
    for word in words:
        assert word in message
    assert isinstance(api_error.value, ValueError)

    out = tmp_path / "out"
    assert cli.main(["simulate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()  # nothing is written for a rejected scenario


def test_model_file_that_does_not_parse(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ScenarioError, match="model_url.*broken.urdf"):
        build_diagram(Scenario(model_url=str(broken)))


def model_with(tmp_path, joint, **limit):
    """The reference model with these attributes of `joint`'s <limit> set (None removes one)."""
    tree = reference_model()
    element = joint_limit(tree, joint)
    for name, value in limit.items():
        name = ACCELERATION if name == "acceleration" else name
        if value is None:
            del element.attrib[name]
        else:
            element.set(name, value)
    return write_model(tree, tmp_path / "edited.urdf")


@pytest.mark.parametrize("joint, limit, words", [
    ("arm_joint_2", {"velocity": "0"}, ["arm_joint_2", "velocity"]),
    ("arm_joint_3", {"acceleration": None}, ["arm_joint_3", "acceleration", "drake:acceleration"]),
    ("arm_joint_2", {"lower": "1", "upper": "-1"}, ["model_url", "arm_joint_2", "lower = 1 is above upper = -1"]),
])
def test_bad_limits_in_the_model_are_rejected(tmp_path, joint, limit, words):
    with pytest.raises(ScenarioError) as error:
        build_diagram(Scenario(model_url=model_with(tmp_path, joint, **limit)))
    for word in words:
        assert word in str(error.value)


def test_missing_scenario_file():
    with pytest.raises(ScenarioError, match="no_such.yaml.*is no scenario file.*paper_sim1"):
        load_scenario("no_such.yaml")


def test_api_scenario_values_are_checked_too():
    scenario = Scenario()
    scenario.controller.period = -0.02
    with pytest.raises(ScenarioError, match="controller.period"):
        build_diagram(scenario)


def test_valid_bundled_scenarios_pass():
    for name in ("paper_sim1", "paper_sim2", "paper_sim1_no_stc", "paper_sim2_no_stc"):
        scenario = load_scenario(name)
        assert build_diagram(scenario).initial_margin > 0
        assert np.isfinite(scenario.initial_configuration()).all()


@pytest.mark.parametrize("text", ["", "# only a comment\n"])
def test_an_empty_scenario_file_keeps_every_default(tmp_path, text):
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    with pytest.warns(ScenarioNotice):
        assert load_scenario(path) == Scenario()


def test_a_scenario_file_overrides_another(tmp_path):
    base, change = tmp_path / "base.yaml", tmp_path / "change.yaml"
    base.write_text("initial_heading_deg: 180\ncontroller: {stability_weight: 0.01}\n")
    change.write_text("controller: {enforce_stc: false}\n")
    combined = load_scenario(change, defaults=load_scenario(base))
    assert combined.initial_heading_deg == 180
    assert combined.controller.stability_weight == 0.01 and not combined.controller.enforce_stc


def test_every_joint_missing_an_acceleration_limit_is_named_in_one_error(tmp_path):
    tree = reference_model()
    for joint in ("arm_joint_1", "arm_joint_3"):
        del joint_limit(tree, joint).attrib[ACCELERATION]
    with pytest.raises(ScenarioError) as error:
        build_diagram(Scenario(model_url=write_model(tree, tmp_path / "two_missing.urdf")))
    message = str(error.value)
    assert "joints 'arm_joint_1', 'arm_joint_3' of the model: acceleration limits must be finite" in message
    assert "robot.acceleration_limits.arm_joint_1/arm_joint_3" in message


def test_a_negative_link_mass_is_refused_by_name(tmp_path):
    """Drake would run such a link on a mass of its own choosing, not the model's."""
    tree = reference_model()
    link = next(link for link in tree.getroot().iter("link") if link.get("name") == "link2")
    link.find("inertial/mass").set("value", "-8.4")
    with pytest.raises(ScenarioError, match=r"link 'link2' \(-8.4 kg\) a negative <mass value>"):
        build_diagram(Scenario(model_url=write_model(tree, tmp_path / "negative_mass.urdf")))
