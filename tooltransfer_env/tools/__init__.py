"""Tools the arm holds: the Tool type, the registry, meshes, tooltips and ground truth.

The five built-in tools are read from ``models/tools/<name>/`` (generated offline by
``python -m tooltransfer_env.tools.generate`` and committed).  Frame conventions (tool frame,
grasp, tooltips) are in :mod:`tooltransfer_env.tools.frames`.  Populations of generated tools
around each design: :mod:`tooltransfer_env.tools.families`.

>>> from tooltransfer_env import tools
>>> tools.get("hammer").tooltip_in_tcp("hook")  # the claw tip in the TCP frame  # doctest: +SKIP
"""

from tooltransfer_env.tools.attach import (
    arm_scene_with_tool,
    attach_tool,
    close_fingers,
    finger_position,
    tool_body_name,
    tooltip_site_name,
)
from tooltransfer_env.tools.ground_truth import (
    DEFAULT_SIMILAR_TOLERANCE_DEG,
    tooltip_relation,
    tooltip_relation_angle,
    tooltip_similar,
    true_transform,
)
from tooltransfer_env.tools.registry import (
    BUILTIN_TOOLS,
    REPLACEMENT_TOOLS,
    SOURCE_TOOLS,
    get,
    names,
    register,
    resolve,
)
from tooltransfer_env.tools.tool import ROLES, TASKS, Tool


def __getattr__(name: str):
    """Import ``tools.from_mesh`` on first use.

    It needs trimesh and CoACD, which loading the built-in tools does not.
    """
    if name == "from_mesh":
        from tooltransfer_env.tools.user import from_mesh

        return from_mesh
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BUILTIN_TOOLS",
    "DEFAULT_SIMILAR_TOLERANCE_DEG",
    "REPLACEMENT_TOOLS",
    "ROLES",
    "SOURCE_TOOLS",
    "TASKS",
    "Tool",
    "arm_scene_with_tool",
    "attach_tool",
    "close_fingers",
    "finger_position",
    "from_mesh",
    "get",
    "names",
    "register",
    "resolve",
    "tool_body_name",
    "tooltip_relation",
    "tooltip_relation_angle",
    "tooltip_similar",
    "tooltip_site_name",
    "true_transform",
]
