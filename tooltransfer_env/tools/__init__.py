"""Tools the arm holds: the Tool type, the registry, meshes, tooltips and ground truth.

The five built-in tools are read from ``models/tools/<name>/`` (generated offline by
``python -m tooltransfer_env.tools.generate`` and committed).  Frame conventions (tool frame,
grasp, tooltips) are in :mod:`tooltransfer_env.tools.frames`.  Populations of generated tools
around each design: :mod:`tooltransfer_env.tools.families`.

>>> from tooltransfer_env import tools
>>> tools.get("hammer").tooltip_in_tcp("hook")  # the claw tip in the TCP frame  # doctest: +SKIP
"""

from tooltransfer_env.tasks import TASKS
from tooltransfer_env.tools import registry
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
    MEMBER_NAME,
    REPLACEMENT_TOOLS,
    SOURCE_TOOLS,
    names,
    register,
)
from tooltransfer_env.tools.tool import ROLES, Tool


def get(name: str) -> Tool:
    """The registered tool called ``name``; a family member's name rebuilds that member.

    An unknown name raises ``ValueError`` listing the valid ones (``TypeError`` for a name
    that is not a string); a name shaped like a member's (``<family>.s<seed>.<index>``) is
    built from its family, cached and registered (:mod:`~tooltransfer_env.tools.families`).
    """
    if isinstance(name, str) and name not in registry.names() and MEMBER_NAME.fullmatch(name):
        return _member(name)
    return registry.get(name)


def resolve(tool: Tool | str) -> Tool:
    """``tool`` itself if it is a :class:`Tool`, else :func:`get` of that name."""
    return tool if isinstance(tool, Tool) else get(tool)


def _member(name: str) -> Tool:
    """The family member called ``name``, rebuilt from its name (and registered)."""
    # Imported only now: the families' designs import trimesh (~1.5 s).
    from tooltransfer_env.tools import families

    member = families.Member.parse(name)
    if member is None:
        raise ValueError(
            f"unknown tool {name!r}: it is shaped like a family member's name "
            f"(<family>.s<seed>.<index>) but {MEMBER_NAME.fullmatch(name)['family']!r} is no "
            f"tool family; valid families: {', '.join(families.FAMILIES)}"
        )
    try:
        return families.member_tool(member)
    except ValueError as error:
        raise ValueError(
            f"cannot build family member {name!r}: {error}; generate its family with "
            f"tooltransfer_env.tools.families.generate({member.family!r}, n, seed="
            f"{member.seed}), or pick another member"
        ) from error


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
