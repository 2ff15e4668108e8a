"""Inverse kinematics: accuracy over the tabletop workspace, honest failures, bad input."""

import time
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
from joint_limits import within_limits

from tooltransfer_env import assets
from tooltransfer_env import geometry as geo
from tooltransfer_env.robot.ik import InverseKinematics
from tooltransfer_env.robot.kinematics import ForwardKinematics
from tooltransfer_env.robot.names import ArmIndex
from tooltransfer_env.robot.tracking import TrackingIK
from tooltransfer_env.robot.workspace import TABLETOP_BOUNDS, tabletop_targets

POSITION_GOAL = 1e-3  # m
ROTATION_GOAL = np.deg2rad(0.5)


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(assets.arm_scene_xml()))


@pytest.fixture(scope="module")
def ik(model):
    return InverseKinematics(model)


def test_reachable_tabletop_targets_are_solved_to_a_millimetre_and_half_a_degree(model, ik):
    fk = ForwardKinematics(model)
    targets = tabletop_targets(fk, 200, np.random.default_rng(2024))
    results, seconds = [], []
    for target in targets:
        start = time.perf_counter()
        results.append(ik.solve(target))
        seconds.append(time.perf_counter() - start)
    solved = 0
    for target, result in zip(targets, results, strict=True):
        position, rotation = geo.pose_distance(fk.pose(result.q), target)  # check independently
        assert position == pytest.approx(result.position_error, abs=1e-9)
        assert rotation == pytest.approx(result.rotation_error, abs=1e-6)
        assert result.success == (
            position <= ik.position_tolerance and rotation <= ik.rotation_tolerance
        )
        assert within_limits(ik.arm, result.q)
        solved += position <= POSITION_GOAL and rotation <= ROTATION_GOAL
    rate = solved / len(targets)
    print(
        f"IK: {rate:.1%} of {len(targets)} within 1 mm / 0.5 deg; solve time median "
        f"{np.median(seconds) * 1e3:.2f} ms, p95 {np.percentile(seconds, 95) * 1e3:.2f} ms; "
        f"iterations median {np.median([r.iterations for r in results]):.0f}"
    )
    assert rate >= 0.99


def test_sampled_targets_lie_in_the_workspace_and_face_the_table(model):
    targets = tabletop_targets(ForwardKinematics(model), 20, np.random.default_rng(1))
    assert np.all(
        (targets[:, :3] >= TABLETOP_BOUNDS[:, 0]) & (targets[:, :3] <= TABLETOP_BOUNDS[:, 1])
    )
    assert np.all(geo.rotate(targets[:, 3:], [0.0, 0.0, 1.0])[:, 2] < 0.0)
    with pytest.raises(ValueError, match="count must be >= 1"):
        tabletop_targets(ForwardKinematics(model), 0, np.random.default_rng(1))


def test_unreachable_target_fails_with_its_errors(ik):
    target = np.array([2.0, 0.0, 0.3, 0.0, 1.0, 0.0, 0.0])  # 2 m away; reach is < 1 m
    result = ik.solve(target)
    print(f"unreachable: success={result.success}, position error {result.position_error:.3f} m")
    assert not result.success
    assert result.position_error > 1.0
    assert result.iterations > 0
    assert within_limits(ik.arm, result.q)


def test_track_follows_small_moves_cheaply_and_falls_back_when_it_must(model, ik):
    fk = ForwardKinematics(model)
    q = ik.arm.home_qpos
    start = fk.pose(q)
    for step in range(1, 30):  # 3 mm and ~0.5 deg per call, like a control step
        target = start.copy()
        target[:3] += [0.003 * step, -0.002 * step, -0.001 * step]
        target[3:] = geo.multiply(geo.quat_from_axis_angle([0, 0, 1], 0.01 * step), start[3:])
        result = ik.track(target, q)
        assert result.success
        assert result.iterations <= 3  # no fallback needed for small moves
        q = result.q
    far = ik.track([0.35, 0.25, 0.1, 0.0, 1.0, 0.0, 0.0], ik.arm.home_qpos)  # a big jump
    assert far.iterations > 3  # went through the mink fallback
    assert far.success == (
        far.position_error <= ik.position_tolerance and far.rotation_error <= ik.rotation_tolerance
    )


def test_target_given_as_an_offset_from_the_tcp(model, ik):
    fk = ForwardKinematics(model)
    q_goal = ik.arm.home_qpos + np.array([0.2, -0.1, 0.1, 0.2, -0.1, 0.1, 0.3])
    tcp = fk.pose(q_goal)
    tooltip_in_tcp = geo.make_pose([0.02, 0.0, 0.25], geo.quat_from_axis_angle([1, 0, 0], 0.4))
    tooltip = geo.compose(tcp, tooltip_in_tcp)
    result = ik.solve(tooltip, frame_offset=tooltip_in_tcp)
    assert result.success
    reached = geo.compose(fk.pose(result.q), tooltip_in_tcp)
    position, rotation = geo.pose_distance(reached, tooltip)
    assert position < 1e-4 and rotation < 1e-3


@pytest.fixture(scope="module")
def task_like_model():
    """The arm under a prefix, a rigid tool with a tip site, a free box and a table."""
    world = mujoco.MjSpec()
    world.option.timestep = 0.002
    world.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    box = world.worldbody.add_body(name="box", pos=[0.5, 0.0, 0.05])
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.03])
    arm = mujoco.MjSpec.from_file(str(assets.arm_xml()))
    world.worldbody.add_frame().attach_body(arm.body("base"), "arm/", "")
    mount = world.site("arm/tool_mount")
    tool = world.body("arm/gripper_base").add_body(name="tool", pos=mount.pos, quat=mount.quat)
    tool.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.2, 0, 0.1], size=[0.01])
    tool.add_site(name="tool/tip", pos=[0.2, 0.0, 0.1], quat=[0.9239, 0.0, 0.3827, 0.0])
    return world.compile()


def test_ik_drives_a_tool_tip_in_a_prefixed_scene_with_free_objects(task_like_model):
    ik = InverseKinematics(task_like_model, frame="tool/tip", prefix="arm/")
    fk = ForwardKinematics(task_like_model, prefix="arm/")
    goal = fk.pose(ik.arm.home_qpos + 0.15, "tool/tip")
    result = ik.solve(goal)
    assert result.success
    position, rotation = geo.pose_distance(fk.pose(result.q, "tool/tip"), goal)
    assert position < 1e-4 and rotation < 1e-3


def test_frames_not_rigidly_attached_to_the_gripper_are_refused(model, task_like_model):
    with pytest.raises(ValueError, match="not rigidly attached to the gripper"):
        InverseKinematics(model, frame="link_3", kind="body")
    with pytest.raises(ValueError, match="not rigidly attached to the gripper"):
        InverseKinematics(model, frame="left_finger", kind="body")  # slides
    with pytest.raises(ValueError, match="not rigidly attached to the gripper"):
        InverseKinematics(task_like_model, frame="box", kind="body", prefix="arm/")


def test_unknown_frame_names_list_the_valid_ones(model):
    with pytest.raises(ValueError, match=r"unknown site name 'tooltip'; valid site names: tcp"):
        InverseKinematics(model, frame="tooltip")
    with pytest.raises(ValueError, match=r"unknown frame kind 'geom'; valid frame kinds"):
        InverseKinematics(model, frame="tcp", kind="geom")


@pytest.mark.parametrize(
    "target, message",
    [
        ([0.4, 0.0, 0.2, np.nan, 1.0, 0.0, 0.0], "NaN or inf"),
        ([0.4, np.inf, 0.2, 0.0, 1.0, 0.0, 0.0], "NaN or inf"),
        ([0.4, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0], "zero norm"),
        ([0.4, 0.0, 0.2, 0.0, 1.0, 0.0], r"shape \(\.\.\., 7\)"),
        (np.tile([0.4, 0.0, 0.2, 0.0, 1.0, 0.0, 0.0], (2, 1)), r"single pose of shape \(7,\)"),
    ],
)
def test_bad_targets_raise(ik, target, message):
    with pytest.raises(ValueError, match=message):
        ik.solve(target)
    with pytest.raises(ValueError, match=message):
        ik.track(target, ik.arm.home_qpos)


def test_bad_offsets_and_starts_raise(ik):
    good = [0.4, 0.0, 0.2, 0.0, 1.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="frame offset quaternion has zero norm"):
        ik.solve(good, frame_offset=[0, 0, 0.1, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"arm joint values must have shape \(7,\)"):
        ik.solve(good, q_init=np.zeros(9))
    with pytest.raises(ValueError, match="max_iterations must be >= 1"):
        ik.solve(good, max_iterations=0)


def _arm_with_a_joint_between_link_3_and_link_4() -> mujoco.MjModel:
    """The arm with a light pendulum hung on link_3 ahead of link_4: MuJoCo numbers dofs in
    body order, so the pendulum's hinge sits between the arm's third and fourth dofs."""
    root = ET.parse(assets.arm_xml()).getroot()
    link_3 = root.find(".//body[@name='link_3']")
    pendulum = ET.Element("body", name="pendulum", pos="0 0 0.05")
    ET.SubElement(pendulum, "joint", name="pendulum_hinge", type="hinge", axis="1 0 0")
    ET.SubElement(pendulum, "geom", type="sphere", size="0.01", mass="0.01", contype="0")
    link_3.insert(list(link_3).index(link_3.find("body[@name='link_4']")), pendulum)
    key = root.find(".//key[@name='home']")
    qpos = key.get("qpos").split()
    key.set("qpos", " ".join([*qpos[:3], "0", *qpos[3:]]))
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def test_tracking_ik_gathers_the_arms_dofs_when_another_joint_lies_between_them(model):
    interleaved = _arm_with_a_joint_between_link_3_and_link_4()
    arm, plain_arm = ArmIndex.from_model(interleaved), ArmIndex.from_model(model)
    assert list(arm.dof) == [0, 1, 2, 4, 5, 6, 7]  # not consecutive: the pendulum's dof is 3
    fk = ForwardKinematics(model)
    rng = np.random.default_rng(3)
    for _ in range(5):
        goal = fk.pose(plain_arm.home_qpos + rng.uniform(-0.3, 0.3, 7))
        plain = TrackingIK(model, plain_arm, iterations=60)
        gathered = TrackingIK(interleaved, arm, iterations=60)
        q_plain = plain.solve(goal, plain_arm.home_qpos)
        q = gathered.solve(goal, arm.home_qpos)
        assert gathered.converged and plain.converged
        np.testing.assert_allclose(q, q_plain, atol=1e-9)  # the pendulum changes nothing
        position, rotation = geo.pose_distance(fk.pose(q), goal)
        assert position < 1e-4 and rotation < 1e-3
