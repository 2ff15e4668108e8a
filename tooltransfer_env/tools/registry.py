"""The tool registry: the five built-in tools (loaded from ``models/tools``) and user tools.

Environments look tools up here by name, so a tool registered with :func:`register` (or
:func:`tooltransfer_env.tools.from_mesh`) is accepted everywhere a built-in tool is.
Registration lives in the process that made it: a worker process of a parallel run must
register its user tools too.
"""

from __future__ import annotations

from tooltransfer_env import assets
from tooltransfer_env.tools.metadata import load_tool
from tooltransfer_env.tools.tool import Tool, same_tool
from tooltransfer_env.validation import check_choice

SOURCE_TOOLS: tuple[str, ...] = ("paintbrush", "hammer", "spatula")
"""Tools the tasks are demonstrated with (the paper's source tools, plus a spatula)."""

REPLACEMENT_TOOLS: tuple[str, ...] = ("mug", "scrub-brush")
"""Tools the tasks are transferred to (the paper's replacement tools)."""

BUILTIN_TOOLS: tuple[str, ...] = SOURCE_TOOLS + REPLACEMENT_TOOLS

_tools: dict[str, Tool] = {}


def _load_builtins() -> None:
    if _tools:
        return
    for name in BUILTIN_TOOLS:
        tool = load_tool(assets.tools_dir() / name)
        if tool.name != name:
            raise ValueError(f"{assets.tools_dir() / name} holds tool {tool.name!r}, not {name!r}")
        _tools[name] = tool


def names() -> tuple[str, ...]:
    """Names of every registered tool: the built-in ones first, then user tools in order."""
    _load_builtins()
    return tuple(_tools)


def get(name: str) -> Tool:
    """The tool called ``name``; an unknown name raises ``ValueError`` listing the valid ones.

    A name that is not a string (``None``, a number) raises ``TypeError`` listing them too.
    """
    _load_builtins()
    if not isinstance(name, str):
        raise TypeError(
            f"a tool name must be a string; got {type(name).__name__} {name!r}; valid tools: "
            f"{', '.join(sorted(_tools))}"
        )
    return _tools[check_choice("tool", name, _tools)]


def resolve(tool: Tool | str) -> Tool:
    """``tool`` itself if it is a :class:`Tool`, else the registered tool of that name."""
    return tool if isinstance(tool, Tool) else get(tool)


def register(tool: Tool, *, replace: bool = False) -> Tool:
    """Add ``tool`` to the registry under ``tool.name`` and return it.

    Registering an identical tool again is a no-op.  A different tool under a taken name
    raises ``ValueError`` unless ``replace`` is true; built-in tools are never replaced.
    """
    _load_builtins()
    existing = _tools.get(tool.name)
    if existing is not None and not same_tool(existing, tool):
        if tool.name in BUILTIN_TOOLS:
            raise ValueError(
                f"{tool.name!r} is a built-in tool and cannot be replaced; built-in tools: "
                f"{', '.join(BUILTIN_TOOLS)}"
            )
        if not replace:
            raise ValueError(
                f"a different tool {tool.name!r} is already registered; pick another name or "
                "pass replace=True"
            )
    _tools[tool.name] = tool
    return tool
