"""Gymnasium ids of the environments, registered on ``import tooltransfer_env``.

* ``ToolTransfer/Hook-v0``, ``ToolTransfer/Sweep-v0``, ``ToolTransfer/Hammer-v0``: one per task;
  the tool is the ``tool=`` keyword (any registered tool, user tools included).
* ``ToolTransfer/<Task>-<Tool>-v0`` for every task and built-in tool, e.g.
  ``ToolTransfer/Sweep-Mug-v0``, ``ToolTransfer/Hook-Scrub-Brush-v0``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register

from tooltransfer_env.tasks import TASK_TYPES
from tooltransfer_env.tools import REPLACEMENT_TOOLS, SOURCE_TOOLS

NAMESPACE = "ToolTransfer"
ENTRY_POINT = "tooltransfer_env.envs.tool_transfer:ToolTransferEnv"
VERSION = 0


def _title(name: str) -> str:
    return "-".join(word.capitalize() for word in name.split("-"))


def env_id(task: str, tool: str | None = None) -> str:
    """The id of ``task``, or of a task-tool pair, e.g. ``ToolTransfer/Hook-Mug-v0``."""
    name = _title(task) if tool is None else f"{_title(task)}-{_title(tool)}"
    return f"{NAMESPACE}/{name}-v{VERSION}"


def _register_all() -> tuple[str, ...]:
    ids = []
    for task, task_type in TASK_TYPES.items():
        ids.append(env_id(task))
        register(
            ids[-1],
            entry_point=ENTRY_POINT,
            max_episode_steps=task_type.default_episode_steps,
            kwargs={"task": task},
        )
        for tool in SOURCE_TOOLS + REPLACEMENT_TOOLS:
            ids.append(env_id(task, tool))
            register(
                ids[-1],
                entry_point=ENTRY_POINT,
                max_episode_steps=task_type.default_episode_steps,
                kwargs={"task": task, "tool": tool},
            )
    return tuple(ids)


ENV_IDS: tuple[str, ...] = _register_all()
"""Every registered id: per task, its task id then its five task-tool ids."""
