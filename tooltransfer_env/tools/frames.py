"""Frame conventions of a tool: the tool frame, the grasp frame and tooltip frames.

**Tool frame.** Each tool's meshes are written in their own tool frame (for the stick-like
tools: origin at the butt of the handle, +z along the handle towards the working end).

**Grasp.** ``grasp`` is the pose of the tool frame in the TCP frame of the gripper (site
``tcp``: +z the approach direction out of the flange, +y the finger-closing direction).  It is
built from a grasp point on the handle (which lands on the TCP, between the finger pads), the
approach direction and the closing direction, all given in the tool frame.

**Tooltips.** A tooltip is a named frame on a working surface, given in the tool frame.  One
convention holds for every tooltip of every tool:

* origin: on the working surface, where it touches the object;
* +z: the outward normal of that surface, i.e. the direction in which the surface acts on the
  object — the strike direction of a hammer face, the push direction of a sweeping face, the
  pull direction of a hook (a hook's surface faces back towards the robot);
* +x: tangent to the surface, pointing away from the hand — the tool's body lies on the
  tooltip's −x side.  (Because +z already is the direction of work for all three tasks, +x is
  the working direction of the *tool*: the way it points out of the hand.)  Where the hand lies
  on the normal line through the tooltip, the tool's design names the tangent it uses.
* +y = z × x.

This is what the tasks rely on: with the **hammer** tooltip, +z points down at the peg top
(rotation about +z is free); with the **sweep** tooltip, +z points along the sweep and +x down
at the surface the balls lie on, so the tool rises above the tooltip; with the **hook**
tooltip, +z points from behind the box towards the robot and +x down, so the tool hangs behind
the box or reaches over it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from tooltransfer_env import geometry
from tooltransfer_env.geometry import frame_pose as frame_pose  # tooltips are built with it


def grasp_pose(point: ArrayLike, approach: ArrayLike, closing: ArrayLike) -> np.ndarray:
    """Pose of the tool frame in the TCP frame for a grasp given in tool coordinates.

    Args:
        point: the point of the handle that lies at the TCP (between the finger pads).
        approach: the TCP's +z (approach) direction, in tool coordinates.
        closing: the TCP's +y (finger-closing) direction; made orthogonal to ``approach``.
    """
    tcp_in_tool = frame_pose(point, approach, np.cross(closing, approach))
    return geometry.inverse(tcp_in_tool)
