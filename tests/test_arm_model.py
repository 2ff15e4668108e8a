"""The Jaco2 MJCF and its scene: structure, limits, masses, gripper, home, warnings, drift."""

import mujoco
import numpy as np
import pytest
from joint_limits import within_limits

from tooltransfer_env import assets
from tooltransfer_env import geometry as geo
from tooltransfer_env.robot.names import ARM_JOINTS, FINGER_JOINTS, HOME_KEY, ArmIndex

# models/jaco2/SPEC.md §1.1 (revolute limits) and §1.4 item 5 (peak torques), in the model's units.
LIMITS_DEG = {"joint_2": (47, 313), "joint_4": (30, 330), "joint_6": (65, 295)}
CONTINUOUS = ("joint_1", "joint_3", "joint_5", "joint_7")
PEAK_TORQUE = {
    **{f"joint_{i}": 30.5 for i in (1, 2, 3, 4)},
    **{f"joint_{i}": 6.8 for i in (5, 6, 7)},
}
XACRO_MASS_BASE_TO_LINK6 = 4.507  # kg, spec §2.1
SPEC_ARM_MASS = 6.18 - 0.727  # kg, spec sheet with hand minus the KG-3 hand (spec §2.1)


@pytest.fixture(scope="module")
def scene():
    return mujoco.MjModel.from_xml_path(str(assets.arm_scene_xml()))


@pytest.fixture(scope="module")
def arm(scene):
    return ArmIndex.from_model(scene)


def home_data(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    mujoco.mj_forward(model, data)
    return data


def arm_self_contacts(model, data, arm):
    """Contacts whose two geoms both belong to the arm (everything below its base body)."""
    roots = model.body_rootid[model.geom_bodyid]
    return [
        (model.body(model.geom_bodyid[c.geom1]).name, model.body(model.geom_bodyid[c.geom2]).name)
        for c in data.contact[: data.ncon]
        if roots[c.geom1] == arm.base_body and roots[c.geom2] == arm.base_body
    ]


def test_robot_file_compiles_alone_and_holds_only_the_robot():
    model = mujoco.MjModel.from_xml_path(str(assets.arm_xml()))
    assert model.nq == len(ARM_JOINTS) + len(FINGER_JOINTS)
    assert model.nu == len(ARM_JOINTS) + 1
    assert model.ngeom == sum(model.body_rootid[model.geom_bodyid] != 0)  # no world geoms


def test_limited_joint_ranges_match_the_spec(scene):
    for name, (low, high) in LIMITS_DEG.items():
        joint = scene.joint(name)
        assert joint.limited[0]
        np.testing.assert_allclose(np.rad2deg(joint.range), [low, high], atol=1e-4)
        np.testing.assert_allclose(scene.actuator(name).ctrlrange, joint.range)


def test_continuous_joints_are_unlimited(scene):
    for name in CONTINUOUS:
        assert not scene.joint(name).limited[0]
        assert not scene.actuator(name).ctrllimited[0]


def test_every_joint_axis_is_local_z_and_every_arm_actuator_is_named_like_its_joint(scene):
    for name in ARM_JOINTS:
        np.testing.assert_array_equal(scene.joint(name).axis, [0, 0, 1])
        actuator = scene.actuator(name)
        assert scene.joint(actuator.trnid[0]).name == name
        np.testing.assert_allclose(actuator.forcerange, [-PEAK_TORQUE[name], PEAK_TORQUE[name]])


def test_masses_are_the_xacro_masses_scaled_to_the_spec_total(scene, arm):
    arm_links = ["base"] + [f"link_{i}" for i in range(1, 7)]
    total = sum(scene.body(name).mass[0] for name in arm_links)
    assert total == pytest.approx(SPEC_ARM_MASS, abs=0.01)
    assert total / XACRO_MASS_BASE_TO_LINK6 == pytest.approx(1.21, abs=0.005)
    assert scene.body("link_7").mass[0] < 0.05  # the hand mass sits on the gripper
    assert scene.body_subtreemass[arm.gripper_body] == pytest.approx(0.9, abs=0.01)
    assert np.all(scene.body_gravcomp[scene.body_rootid == arm.base_body][1:] == 1)


def test_tcp_is_at_the_pad_centre_along_the_flange_approach_axis(scene, arm):
    data = home_data(scene)
    flange = geo.make_pose(data.xpos[arm.flange_body], data.xquat[arm.flange_body])
    tcp = geo.make_pose(
        data.site_xpos[arm.tcp_site],
        geo.quat_from_matrix(data.site_xmat[arm.tcp_site].reshape(3, 3)),
    )
    in_flange = geo.relative(flange, tcp)
    np.testing.assert_allclose(in_flange[:2], 0.0, atol=1e-9)
    assert 0.142 <= -in_flange[2] <= 0.155
    # TCP +z (approach) is -z of link_7; fingers close along TCP y.
    approach = geo.rotate(in_flange[3:], [0, 0, 1])
    np.testing.assert_allclose(approach, [0, 0, -1], atol=1e-9)
    tcp_rotation = data.site_xmat[arm.tcp_site].reshape(3, 3)
    for name in FINGER_JOINTS:
        axis_in_tcp = tcp_rotation.T @ data.xaxis[scene.joint(name).id]
        np.testing.assert_allclose(np.abs(axis_in_tcp), [0, 1, 0], atol=1e-9)
    np.testing.assert_allclose(
        data.site_xpos[arm.tool_mount_site], data.site_xpos[arm.tcp_site], atol=1e-12
    )
    np.testing.assert_allclose(
        data.site_xmat[arm.tool_mount_site], data.site_xmat[arm.tcp_site], atol=1e-12
    )


def test_pads_have_the_2f85_size(scene, arm):
    pads = [
        g
        for g in range(scene.ngeom)
        if scene.geom_bodyid[g] != arm.gripper_body
        and scene.geom_group[g] == 3
        and scene.body_parentid[scene.geom_bodyid[g]] == arm.gripper_body
        and scene.geom_priority[g] == 1
    ]
    assert len(pads) == 2
    for geom in pads:
        np.testing.assert_allclose(2 * scene.geom_size[geom], [0.022, 0.008, 0.0375])


def test_visual_and_collision_classes_are_separate(scene, arm):
    arm_geoms = np.flatnonzero(scene.body_rootid[scene.geom_bodyid] == arm.base_body)
    visual = arm_geoms[scene.geom_group[arm_geoms] == 2]
    collision = arm_geoms[scene.geom_group[arm_geoms] == 3]
    assert len(visual) > 0 and len(collision) > 0
    assert len(visual) + len(collision) == len(arm_geoms)
    assert np.all(scene.geom_contype[visual] == 0) and np.all(scene.geom_conaffinity[visual] == 0)
    assert np.all(scene.geom_contype[collision] == 1)
    primitives = {
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        mujoco.mjtGeom.mjGEOM_CYLINDER,
        mujoco.mjtGeom.mjGEOM_BOX,
    }
    assert {int(t) for t in scene.geom_type[collision]} <= {int(t) for t in primitives}


def test_home_is_ready_for_tabletop_work(scene, arm):
    data = home_data(scene)
    tcp = data.site(arm.tcp_site)
    assert 0.4 <= tcp.xpos[0] <= 0.5 and abs(tcp.xpos[1]) < 0.02
    assert tcp.xpos[2] == pytest.approx(0.25, abs=0.02)
    approach = tcp.xmat.reshape(3, 3)[:, 2]
    assert approach @ [0, 0, -1] > 0.999
    np.testing.assert_allclose(
        data.qpos[arm.finger_qpos], scene.jnt_range[[scene.joint(n).id for n in FINGER_JOINTS], 1]
    )  # closed
    assert arm.home_gripper_ctrl == scene.actuator_ctrlrange[arm.gripper_actuator, 1]
    np.testing.assert_allclose(arm.home_ctrl, arm.home_qpos)
    assert within_limits(arm, arm.home_qpos)
    assert arm_self_contacts(scene, data, arm) == []
    assert data.ncon == 0  # nothing touches the table either


def test_scene_table_top_is_at_zero_and_the_base_stands_on_it(scene, arm):
    data = home_data(scene)
    top = scene.geom("table_top")
    assert data.geom_xpos[top.id][2] + top.size[2] == pytest.approx(0.0, abs=1e-12)
    assert data.xpos[arm.base_body][2] == 0.0
    assert scene.opt.timestep == 0.002
    assert scene.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_workspace_camera_sees_the_tabletop_workspace_and_the_tcp(scene, arm):
    data = home_data(scene)
    camera = scene.camera("workspace").id
    focal = 1.0 / np.tan(np.deg2rad(scene.cam_fovy[camera]) / 2)
    rotation = data.cam_xmat[camera].reshape(3, 3)
    points = [data.site_xpos[arm.tcp_site]] + [[x, y, 0.0] for x in (0.3, 0.7) for y in (-0.3, 0.3)]
    for point in points:
        local = rotation.T @ (np.asarray(point) - data.cam_xpos[camera])
        assert local[2] < 0  # in front of the camera
        image = focal * local[:2] / -local[2]
        assert np.all(np.abs(image) < 1.0), point  # inside a square frame of that fovy


def test_scene_steps_without_warnings_under_control_noise(scene, arm):
    rng = np.random.default_rng(7)
    data = home_data(scene)
    for _ in range(1000):
        data.ctrl[arm.actuators] = arm.home_ctrl + rng.normal(0.0, 0.05, size=7)
        mujoco.mj_step(scene, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))


def test_holding_home_for_ten_seconds_drifts_under_a_millimetre(scene, arm):
    data = home_data(scene)
    start = data.site_xpos[arm.tcp_site].copy()
    drift = 0.0
    while data.time < 10.0:
        mujoco.mj_step(scene, data)
        drift = max(drift, np.linalg.norm(data.site_xpos[arm.tcp_site] - start))
        assert arm_self_contacts(scene, data, arm) == []
    print(f"home drift over 10 s: {drift:.2e} m")
    assert drift < 1e-3
    assert [w.number for w in data.warning] == [0] * len(data.warning)
