"""Render every registered tool in the gripper with its tooltip frames (headless, EGL).

``python -m tooltransfer_env.tools.picture docs/tools.png`` writes one labelled panel per
tool: the tool held by the gripper (the arm's links hidden), each tooltip frame drawn as
arrows (x red, y green, z blue), named with the task that uses it.  Run with
``MUJOCO_GL=egl`` on a machine without a display (MuJoCo reads it when it is imported).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
from matplotlib.figure import Figure

from tooltransfer_env import assets, geometry
from tooltransfer_env.robot.names import FLANGE_BODY, HOME_KEY, TCP_SITE
from tooltransfer_env.tools.attach import attach_tool, close_fingers, tool_body_name
from tooltransfer_env.tools.families import register_named
from tooltransfer_env.tools.registry import get, names
from tooltransfer_env.tools.tool import Tool

PANEL_SIZE = (520, 440)  # width, height in pixels
AXIS_LENGTH = 0.04
AXIS_WIDTH = 0.002
AXIS_COLOURS = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.75, 0.1, 1.0), (0.1, 0.3, 0.95, 1.0))
CAMERA_AZIMUTH = 120.0
CAMERA_ELEVATION = -30.0


def _holding_model(tool: Tool) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The bare arm at ``home`` holding ``tool``, every geom above ``link_7`` made invisible."""
    spec = mujoco.MjSpec.from_file(str(assets.arm_xml()))
    spec.worldbody.add_light(
        pos=[0.4, -0.6, 1.2], dir=[-0.2, 0.6, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    spec.worldbody.add_light(
        pos=[0.9, 0.5, 0.8], dir=[-0.6, -0.4, -0.5], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    spec.visual.global_.offwidth, spec.visual.global_.offheight = PANEL_SIZE
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.95, 0.95, 0.97],
        rgb2=[0.75, 0.78, 0.82],
        width=64,
        height=384,
    )
    attach_tool(spec, tool)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    close_fingers(model, data, tool)
    mujoco.mj_forward(model, data)
    shown = set(range(model.body(FLANGE_BODY).id, model.nbody))
    for geom in range(model.ngeom):
        if model.geom_bodyid[geom] not in shown:
            model.geom_rgba[geom, 3] = 0.0
    return model, data


def _add_arrow(scene: mujoco.MjvScene, start: np.ndarray, end: np.ndarray, rgba) -> None:
    if scene.ngeom >= scene.maxgeom:
        raise ValueError("the render scene is full; raise maxgeom")
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom,
        mujoco.mjtGeom.mjGEOM_ARROW,
        np.zeros(3),
        np.zeros(3),
        np.eye(3).ravel(),
        np.asarray(rgba, np.float32),
    )
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, AXIS_WIDTH, start, end)
    scene.ngeom += 1


def _project(scene: mujoco.MjvScene, point: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Pixel coordinates (column, row) of a world point in the rendered image."""
    camera = scene.camera[0]
    forward, up = np.array(camera.forward), np.array(camera.up)
    right = np.cross(forward, up)
    # The scene holds two stereo eyes half an interpupillary distance either side of centre.
    centre = 0.5 * (np.array(scene.camera[0].pos) + np.array(scene.camera[1].pos))
    offset = point - centre
    depth = offset @ forward
    x = (offset @ right) * camera.frustum_near / depth
    y = (offset @ up) * camera.frustum_near / depth
    # MuJoCo leaves the width 0 for free cameras and derives it from the viewport's aspect.
    half_width = (
        camera.frustum_width
        or 0.5 * (camera.frustum_top - camera.frustum_bottom) * size[0] / size[1]
    )
    column = (x - (camera.frustum_center - half_width)) / (2 * half_width) * size[0]
    row = (camera.frustum_top - y) / (camera.frustum_top - camera.frustum_bottom) * size[1]
    return np.array([column, row])


def check_display() -> None:
    """Raise ``RuntimeError`` early when MuJoCo has no way to open an OpenGL context.

    MuJoCo picks its GL backend when it is imported, so ``MUJOCO_GL`` must be set before
    Python starts (``MUJOCO_GL=egl`` on a machine without a display).
    """
    if not os.environ.get("MUJOCO_GL") and not os.environ.get("DISPLAY"):
        raise RuntimeError(
            "no display and MUJOCO_GL is not set: run with MUJOCO_GL=egl (headless) or osmesa"
        )


def task_label(tool: Tool, tooltip: str) -> str:
    """``"<tooltip> (<tasks that use it>)"``: one label for a tooltip several tasks share."""
    tasks = [task for task, name in tool.task_tooltips.items() if name == tooltip]
    return f"{tooltip} ({', '.join(tasks)})"


def render_tool(tool: Tool) -> tuple[np.ndarray, list[tuple[str, np.ndarray]]]:
    """One panel: the image and the (label, pixel position) of each drawn frame."""
    check_display()
    model, data = _holding_model(tool)
    body = model.body(tool_body_name(tool)).id
    tool_pose = np.concatenate([data.xpos[body], data.xquat[body]])
    tcp = model.site(TCP_SITE).id
    tcp_pose = np.concatenate([data.site_xpos[tcp], np.empty(4)])
    mujoco.mju_mat2Quat(tcp_pose[3:], data.site_xmat[tcp])
    frames = [
        (task_label(tool, name), geometry.compose(tool_pose, tool.tooltips[name]))
        for name in dict.fromkeys(tool.task_tooltips.values())
    ]
    frames.append(("TCP", tcp_pose))
    points = np.array([pose[:3] for _, pose in frames])
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat = 0.5 * (points.min(axis=0) + points.max(axis=0))
    camera.distance = 1.6 * float(np.max(np.ptp(points, axis=0))) + 0.2
    camera.azimuth, camera.elevation = CAMERA_AZIMUTH, CAMERA_ELEVATION
    with mujoco.Renderer(model, height=PANEL_SIZE[1], width=PANEL_SIZE[0]) as renderer:
        renderer.update_scene(data, camera)
        for _, pose in frames:
            axes = geometry.quat_to_matrix(pose[3:])
            for axis, rgba in enumerate(AXIS_COLOURS):
                _add_arrow(renderer.scene, pose[:3], pose[:3] + AXIS_LENGTH * axes[:, axis], rgba)
        image = renderer.render()
        labels = [(label, _project(renderer.scene, pose[:3], PANEL_SIZE)) for label, pose in frames]
    return image, labels


def picture(path: Path, tool_names: Sequence[str] | None = None) -> Path:
    """Render the named tools (default: all registered) into one labelled PNG at ``path``."""
    tool_names = list(names() if tool_names is None else tool_names)
    columns = 3
    rows = -(-(len(tool_names) + 1) // columns)
    figure = Figure(figsize=(5.2 * columns, 4.6 * rows))  # no pyplot: no GUI backend, no globals
    axes = figure.subplots(rows, columns)
    axes = np.atleast_1d(axes).ravel()
    for ax, name in zip(axes, tool_names, strict=False):
        tool = get(name)
        image, labels = render_tool(tool)
        ax.imshow(image)
        # Labels in a column at the panel's right edge, ordered like their points from top to
        # bottom, each with a leader line: close tooltips stay readable.
        ordered = sorted(labels, key=lambda item: item[1][1])
        spacing = PANEL_SIZE[1] / (len(ordered) + 1)
        for index, (label, point) in enumerate(ordered):
            ax.annotate(
                label,
                point,
                xytext=(PANEL_SIZE[0] - 8, spacing * (index + 1)),
                fontsize=9,
                ha="right",
                va="center",
                bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.5", "alpha": 0.9},
                arrowprops={"arrowstyle": "-", "color": "0.25", "lw": 0.8, "shrinkB": 2},
            )
        ax.set_title(f"{name} — {tool.role}, {tool.mass:.3f} kg", fontsize=12)
    legend = axes[len(tool_names)]
    legend.text(
        0.02,
        0.5,
        "Tooltip frames (one convention for all tools)\n\n"
        "  z (blue): out of the working surface —\n"
        "            the direction it acts on the object\n"
        "  x (red):  along the surface, away from the hand\n"
        "  y (green): z × x\n\n"
        "Label: tooltip name (the tasks that use it).\n"
        "TCP: the gripper's tool centre point\n"
        "(z approach, y finger closing).",
        fontsize=11,
        family="monospace",
        va="center",
    )
    for ax in axes:
        ax.set_axis_off()
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    return path


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", type=Path, help="PNG file to write, e.g. docs/tools.png")
    parser.add_argument("--tools", nargs="*", default=None, help="tools to draw (default: all)")
    args = parser.parse_args(argv)
    register_named(args.tools or ())  # family members (e.g. mug.s0.3) are built from their names
    print(picture(args.output, args.tools))


if __name__ == "__main__":
    main()
