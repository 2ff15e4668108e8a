"""Put a tool in the gripper with ``MjSpec``: a rigid body at the ``tool_mount`` site.

The tool is held rigidly — no joint between gripper and tool — which is the paper's "fixed
relationship between gripper and tooltip".  :func:`attach_tool` adds, under a prefix
(default ``"<tool name>/"``):

* body ``<prefix>tool`` at the grasp pose in the ``tool_mount`` frame (= the TCP frame), with
  the tool's mass, centre of mass and full inertia from its metadata;
* mesh geoms ``<prefix>collision_<i>`` for the convex pieces (collision class: group 3) and
  ``<prefix>visual`` for the visual mesh (group 2, no contacts);
* one site per tooltip, ``<prefix>tooltip_<tooltip name>``, whose frame is the tooltip frame
  (:func:`tooltip_site_name` gives the site a task uses);
* contact exclusions between the tool and ``link_7`` and every body below it (gripper base,
  fingers), so the held tool never fights its own gripper.

**Gravity compensation.** The tool body has ``gravcomp = 1``, like the arm's links: a real
Jaco2 compensates a declared payload, and with it the joint servos hold the commanded pose
whether the gripper holds a 50 g brush or a 0.5 kg hammer, so differences between tools are
differences of geometry, which is what transfer has to learn.  The tool's mass and inertia
still act in every contact and acceleration (a hammer strike carries the hammer's momentum).

The fingers are closed to the handle after compiling: :func:`close_fingers` sets the finger
slides and the ``gripper`` actuator to the tool's handle width.
"""

from __future__ import annotations

import mujoco
import numpy as np

from tooltransfer_env import assets
from tooltransfer_env.robot.names import (
    FINGER_JOINTS,
    FLANGE_BODY,
    GRIPPER_ACTUATOR,
    TOOL_MOUNT_SITE,
    object_id,
)
from tooltransfer_env.tools.tool import Tool

TOOL_BODY = "tool"
VISUAL_GROUP = 2
COLLISION_GROUP = 3
SITE_GROUP = 4  # the arm's sites are in group 4 too
TOOLTIP_SITE_SIZE = 0.004
LEFT_FINGER_BODY = "left_finger"


def default_prefix(tool: Tool) -> str:
    """The prefix :func:`attach_tool` uses unless told otherwise: ``"<tool name>/"``."""
    return f"{tool.name}/"


def tool_body_name(tool: Tool, prefix: str | None = None) -> str:
    """Name of the tool's body once attached."""
    return (default_prefix(tool) if prefix is None else prefix) + TOOL_BODY


def tooltip_site_name(tool: Tool, task: str, prefix: str | None = None) -> str:
    """Name of the site of the tooltip that ``task`` uses, e.g. ``"hammer/tooltip_claw"``."""
    tool.tooltip(task)  # validates the task name
    prefix = default_prefix(tool) if prefix is None else prefix
    return f"{prefix}tooltip_{tool.task_tooltips[task]}"


def tool_spec(tool: Tool) -> mujoco.MjSpec:
    """A spec holding only the tool body, placed at its grasp pose relative to its parent."""
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name=TOOL_BODY, pos=tool.grasp[:3], quat=tool.grasp[3:])
    body.mass = tool.mass
    body.ipos = tool.com
    inertia = tool.inertia
    body.fullinertia = [
        inertia[0, 0],
        inertia[1, 1],
        inertia[2, 2],
        inertia[0, 1],
        inertia[0, 2],
        inertia[1, 2],
    ]
    body.explicitinertial = True
    body.gravcomp = 1.0
    mesh_geom = mujoco.mjtGeom.mjGEOM_MESH
    for index, path in enumerate(tool.collision_meshes):
        name = f"collision_{index}"
        spec.add_mesh(name=name, file=str(path.resolve()))
        body.add_geom(name=name, type=mesh_geom, meshname=name, group=COLLISION_GROUP)
    spec.add_mesh(name="visual", file=str(tool.visual_mesh.resolve()))
    body.add_geom(
        name="visual",
        type=mesh_geom,
        meshname="visual",
        group=VISUAL_GROUP,
        contype=0,
        conaffinity=0,
        rgba=tool.rgba,
    )
    for name, pose in tool.tooltips.items():
        body.add_site(
            name=f"tooltip_{name}",
            pos=pose[:3],
            quat=pose[3:],
            size=[TOOLTIP_SITE_SIZE] * 3,
            group=SITE_GROUP,
        )
    return spec


def attach_tool(
    spec: mujoco.MjSpec, tool: Tool, prefix: str | None = None, arm_prefix: str = ""
) -> mujoco.MjsBody:
    """Attach ``tool`` at the arm's ``tool_mount`` site in ``spec``; returns the tool body.

    Args:
        spec: a spec holding the arm (its names carry ``arm_prefix``).
        tool: the tool to hold.
        prefix: prefix of the tool's names (default ``"<tool name>/"``).
        arm_prefix: prefix the arm was attached with in ``spec`` ("" for the bare arm).
    """
    prefix = default_prefix(tool) if prefix is None else prefix
    mount = spec.site(arm_prefix + TOOL_MOUNT_SITE)
    flange = spec.body(arm_prefix + FLANGE_BODY)
    if mount is None or flange is None:
        raise ValueError(
            f"spec has no arm with prefix {arm_prefix!r}: site {arm_prefix + TOOL_MOUNT_SITE!r} "
            f"or body {arm_prefix + FLANGE_BODY!r} is missing"
        )
    body = mount.attach_body(tool_spec(tool).body(TOOL_BODY), prefix)
    gripper_bodies = [flange, *flange.find_all(mujoco.mjtObj.mjOBJ_BODY)]
    for other in gripper_bodies:
        if other.name != body.name:
            spec.add_exclude(bodyname1=body.name, bodyname2=other.name)
    return body


def arm_scene_with_tool(tool: Tool, prefix: str | None = None) -> mujoco.MjSpec:
    """The arm on its table (``models/jaco2/scene.xml``) holding ``tool``."""
    spec = mujoco.MjSpec.from_file(str(assets.arm_scene_xml()))
    attach_tool(spec, tool, prefix)
    return spec


def finger_position(model: mujoco.MjModel, width: float, arm_prefix: str = "") -> float:
    """Finger slide value (m) at which the pads are ``width`` apart.

    The pads' inner faces are read from the left finger's collision boxes at slide 0 (the
    fingers are mirror images and slide symmetrically); the value is clipped to the slide's
    range.
    """
    body = object_id(model, mujoco.mjtObj.mjOBJ_BODY, arm_prefix + LEFT_FINGER_BODY, "body")
    geoms = [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] == body
        and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        and (model.geom_contype[g] or model.geom_conaffinity[g])
    ]
    half_gap_open = min(abs(model.geom_pos[g, 1]) - model.geom_size[g, 1] for g in geoms)
    joint = object_id(model, mujoco.mjtObj.mjOBJ_JOINT, arm_prefix + FINGER_JOINTS[0], "joint")
    low, high = model.jnt_range[joint]
    return float(np.clip(half_gap_open - 0.5 * width, low, high))


def close_fingers(
    model: mujoco.MjModel, data: mujoco.MjData, tool: Tool, arm_prefix: str = ""
) -> float:
    """Set both finger slides and the ``gripper`` target to hold ``tool``'s handle.

    Call after a reset (e.g. to the ``home`` keyframe); returns the slide value used.  The
    caller runs ``mj_forward`` if it needs derived quantities right away.
    """
    position = finger_position(model, tool.handle_width, arm_prefix)
    for name in FINGER_JOINTS:
        joint = object_id(model, mujoco.mjtObj.mjOBJ_JOINT, arm_prefix + name, "joint")
        data.qpos[model.jnt_qposadr[joint]] = position
    actuator = object_id(
        model, mujoco.mjtObj.mjOBJ_ACTUATOR, arm_prefix + GRIPPER_ACTUATOR, "actuator"
    )
    data.ctrl[actuator] = position
    return position
