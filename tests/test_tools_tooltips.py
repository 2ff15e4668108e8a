"""Each tool can do every task with its task tooltip: geometry checked in the tooltip frame.

In a tooltip frame +z is the direction the surface acts on the object and +x points away from
the hand (tools.frames).  The tasks hold hammer tooltips with +z down, and sweep and hook
tooltips with +x down; so "below the tooltip" is +z for hammering and +x otherwise.  The
gripper is represented by the corners of its collision geoms (fingers closed on the handle).
"""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest

from tooltransfer_env import geometry, tools
from tooltransfer_env.robot.kinematics import pose_by_id
from tooltransfer_env.robot.names import FLANGE_BODY, HOME_KEY, TCP_SITE
from tooltransfer_env.tools import meshes

TOUCH = 0.001  # a surface "touches" a plane within 1 mm
BELOW_TOOLTIP = 0.015 + 1e-6  # sweep/hook: nothing reaches more than 1.5 cm below the tooltip
BOX_ABOVE_TOOLTIP = 0.04  # hook: a box top 4 cm above the tooltip fits under the tool
GRIPPER_BEHIND_FACE = 0.01  # hammer: the gripper stays 1 cm behind the striking face
GRIPPER_ABOVE_SWEEP = 0.02  # sweep: the gripper passes 2 cm above the tooltip
FACE_WIDTH = 0.015  # sweep/hook surfaces are at least 1.5 cm wide
HORIZONTAL = -0.05  # the wrist may be level with the TCP, not below it


def _box_corners(size: np.ndarray) -> np.ndarray:
    return np.array(list(itertools.product(*[(-s, s) for s in size])))


def _cylinder_points(radius: float, half_length: float) -> np.ndarray:
    angles = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
    ring = np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
    return np.vstack([np.column_stack([ring, np.full(16, z)]) for z in (-half_length, half_length)])


def _in_subtree(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body not in (root, 0):
        body = model.body_parentid[body]
    return body == root


@pytest.fixture(scope="module", params=tools.BUILTIN_TOOLS)
def tool_and_gripper(request):
    """A tool, and points on its gripper's collision geoms in the TCP frame."""
    tool = tools.get(request.param)
    model = tools.arm_scene_with_tool(tool).compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    tools.close_fingers(model, data, tool)
    mujoco.mj_kinematics(model, data)
    tcp = pose_by_id(data, "site", model.site(TCP_SITE).id)
    flange = model.body(FLANGE_BODY).id
    tool_body = model.body(tools.tool_body_name(tool)).id
    gripper_bodies = {b for b in range(model.nbody) if _in_subtree(model, b, flange)} - {tool_body}
    points = []
    for geom in range(model.ngeom):
        if model.geom_bodyid[geom] not in gripper_bodies or not model.geom_contype[geom]:
            continue
        size = model.geom_size[geom]
        if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX:
            local = _box_corners(size)
        elif model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            local = _cylinder_points(size[0], size[1])
        else:
            raise AssertionError(f"gripper geom type {model.geom_type[geom]} not handled")
        world = data.geom_xpos[geom] + local @ data.geom_xmat[geom].reshape(3, 3).T
        points.append(geometry.transform_points(geometry.inverse(tcp), world))
    return tool, np.vstack(points)


def _in_tooltip_frame(tool: tools.Tool, task: str, gripper_in_tcp: np.ndarray):
    """Tool vertices, gripper points and the arm direction, all in ``task``'s tooltip frame."""
    to_tooltip = geometry.inverse(tool.tooltip(task))
    # Subdivided so that flat faces have points near the tooltip, not only at their corners.
    dense = meshes.read_obj(tool.visual_mesh).subdivide_to_size(max_edge=0.003)
    vertices = geometry.transform_points(to_tooltip, dense.vertices)
    tcp_to_tooltip = geometry.inverse(tool.tooltip_in_tcp(task))
    gripper = geometry.transform_points(tcp_to_tooltip, gripper_in_tcp)
    arm = geometry.rotate(tcp_to_tooltip[3:], [0.0, 0.0, -1.0])  # from the TCP to the wrist
    return vertices, gripper, arm


def _width(vertices: np.ndarray) -> float:
    """Width (along y) of the surface around the tooltip: material within 1 cm of it."""
    near = (vertices[:, 2] > -0.01) & (np.abs(vertices[:, 0]) < 0.01)
    return float(np.ptp(vertices[near, 1])) if near.any() else 0.0


def test_hammer_tooltip_is_the_first_thing_to_meet_the_peg(tool_and_gripper):
    tool, gripper_in_tcp = tool_and_gripper
    vertices, gripper, arm = _in_tooltip_frame(tool, "hammer", gripper_in_tcp)
    assert vertices[:, 2].max() <= TOUCH
    assert gripper[:, 2].max() <= -GRIPPER_BEHIND_FACE
    assert -arm[2] >= HORIZONTAL  # up is -z: the wrist is not below the TCP


def test_sweep_tooltip_is_a_leading_face_that_skims_the_surface(tool_and_gripper):
    tool, gripper_in_tcp = tool_and_gripper
    vertices, gripper, arm = _in_tooltip_frame(tool, "sweep", gripper_in_tcp)
    assert vertices[:, 0].max() <= BELOW_TOOLTIP
    low = vertices[:, 0] > -0.02  # the band that meets the balls
    assert vertices[low, 2].max() <= TOUCH
    assert _width(vertices) >= FACE_WIDTH
    assert gripper[:, 0].max() <= -GRIPPER_ABOVE_SWEEP
    assert -arm[0] >= HORIZONTAL  # up is -x


def test_hook_tooltip_can_go_behind_a_box_and_pull_it(tool_and_gripper):
    tool, gripper_in_tcp = tool_and_gripper
    vertices, gripper, arm = _in_tooltip_frame(tool, "hook", gripper_in_tcp)
    assert vertices[:, 0].max() <= BELOW_TOOLTIP
    over_box = vertices[:, 2] > TOUCH  # on the robot's side of the pulling surface
    assert np.all(vertices[over_box, 0] <= -BOX_ABOVE_TOOLTIP)
    gripper_over_box = gripper[:, 2] > -TOUCH
    assert np.all(gripper[gripper_over_box, 0] <= -BOX_ABOVE_TOOLTIP)
    assert _width(vertices) >= FACE_WIDTH
    assert -arm[0] >= HORIZONTAL  # up is -x
    assert arm[2] >= 0.0  # the arm comes from the robot's side of the box
