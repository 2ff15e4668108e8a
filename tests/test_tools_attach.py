"""Every tool in the gripper: compiles and steps cleanly, sits at its grasp, fingers closed."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tooltransfer_env import geometry, tools
from tooltransfer_env.robot.kinematics import pose_by_id
from tooltransfer_env.robot.names import FLANGE_BODY, HOME_KEY, TCP_SITE

STEP_SECONDS = 1.0


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {
        mujoco.mjtWarning(i).name: int(data.warning[i].number)
        for i in range(len(data.warning))
        if data.warning[i].number
    }


@pytest.fixture(scope="module", params=tools.BUILTIN_TOOLS)
def held(request):
    tool = tools.get(request.param)
    model = tools.arm_scene_with_tool(tool).compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    tools.close_fingers(model, data, tool)
    mujoco.mj_forward(model, data)
    return tool, model, data


def _tooltip_in_tcp(model, data, tool, task) -> np.ndarray:
    tcp = pose_by_id(data, "site", model.site(TCP_SITE).id)
    site = pose_by_id(data, "site", model.site(tools.tooltip_site_name(tool, task)).id)
    return geometry.relative(tcp, site)


def test_attached_tool_compiles_and_steps_one_second_without_warnings(held):
    tool, model, data = held
    assert _warnings(data) == {}
    for _ in range(round(STEP_SECONDS / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert _warnings(data) == {}
    assert np.all(np.isfinite(data.qpos))
    # Rigidly held: after a second of physics every tooltip is still where the grasp puts it.
    for task in tools.TASKS:
        position, angle = geometry.pose_distance(
            _tooltip_in_tcp(model, data, tool, task), tool.tooltip_in_tcp(task)
        )
        assert position < 1e-9 and angle < 1e-9


def test_tooltip_sites_sit_at_grasp_composed_with_tooltip(held):
    tool, model, data = held
    for name in tool.tooltips:
        model.site(f"{tool.name}/tooltip_{name}")  # every tooltip has its site
    for task in tools.TASKS:
        position, angle = geometry.pose_distance(
            _tooltip_in_tcp(model, data, tool, task), tool.tooltip_in_tcp(task)
        )
        assert position < 1e-9 and angle < 1e-9


def test_tool_body_has_the_metadata_inertia_and_gravity_compensation(held):
    tool, model, _ = held
    body = model.body(tools.tool_body_name(tool))
    assert body.mass[0] == pytest.approx(tool.mass)
    np.testing.assert_allclose(
        np.sort(body.inertia), np.sort(np.linalg.eigvalsh(tool.inertia)), rtol=1e-6
    )
    np.testing.assert_allclose(body.ipos, tool.com, atol=1e-12)
    assert model.body_gravcomp[body.id] == 1.0
    assert model.body_jntnum[body.id] == 0  # rigid: no joint between gripper and tool


def test_tool_geoms_are_split_into_collision_and_visual_groups(held):
    tool, model, _ = held
    body = model.body(tools.tool_body_name(tool)).id
    geoms = np.flatnonzero(model.geom_bodyid == body)
    collision = [g for g in geoms if model.geom_group[g] == 3]
    visual = [g for g in geoms if model.geom_group[g] == 2]
    assert len(collision) == len(tool.collision_meshes) and len(visual) == 1
    assert all(model.geom_contype[g] and model.geom_conaffinity[g] for g in collision)
    assert all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0 for g in visual)


def test_contacts_with_the_gripper_and_link_7_are_excluded(held):
    tool, model, _ = held
    body = model.body(tools.tool_body_name(tool)).id
    flange = model.body(FLANGE_BODY).id
    gripper = {b for b in range(model.nbody) if b == flange or _descends(model, b, flange)} - {body}
    pairs = {
        (int(signature) >> 16, int(signature) & 0xFFFF) for signature in model.exclude_signature
    }
    excluded = {b for a, b in pairs if a == body} | {a for a, b in pairs if b == body}
    assert gripper <= excluded, (gripper, excluded)


def _descends(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body != 0:
        body = model.body_parentid[body]
        if body == ancestor:
            return True
    return False


def test_fingers_close_to_the_handle_width(held):
    tool, model, data = held
    pads = [
        g
        for g in range(model.ngeom)
        if model.geom_priority[g] == 1 and model.geom_contype[g]  # the arm's pad class
    ]
    assert len(pads) == 2
    tcp = model.site(TCP_SITE).id
    closing = data.site_xmat[tcp].reshape(3, 3)[:, 1]
    centres = [data.geom_xpos[g] @ closing for g in pads]
    half_thickness = [model.geom_size[g, 1] for g in pads]
    gap = abs(centres[0] - centres[1]) - sum(half_thickness)
    assert gap == pytest.approx(tool.handle_width, abs=1e-6)
    gripper = model.actuator("gripper").id
    assert data.ctrl[gripper] == pytest.approx(tools.finger_position(model, tool.handle_width))


def test_tool_prefix_and_site_names():
    hammer = tools.get("hammer")
    assert tools.tooltip_site_name(hammer, "hook") == "hammer/tooltip_claw"
    assert tools.tooltip_site_name(hammer, "hammer", prefix="t/") == "t/tooltip_face"
    assert tools.tool_body_name(hammer) == "hammer/tool"
    spec = tools.arm_scene_with_tool(hammer, prefix="held/")
    model = spec.compile()
    model.site("held/tooltip_head_side")
    with pytest.raises(ValueError, match="no arm with prefix 'arm/'"):
        tools.attach_tool(spec, hammer, prefix="again/", arm_prefix="arm/")
