"""Gymnasium ids of the environments, registered on ``import tooltransfer_env``.

* ``ToolTransfer/Hook-v2``, ``ToolTransfer/Sweep-v2``, ``ToolTransfer/Hammer-v2``: one per task;
  the tool is the ``tool=`` keyword (any registered tool, user tools included).
* ``ToolTransfer/<Task>-<Tool>-v2`` for every task and built-in tool, e.g.
  ``ToolTransfer/Sweep-Mug-v2``, ``ToolTransfer/Hook-Scrub-Brush-v2``; the id fixes the tool,
  so ``tool=`` with another tool is an error (use the task's id for that).

Earlier versions are no longer registered (the env's version history): ``-v1`` paid the
reward's performance term for the objects' state whoever moved them; ``-v0``'s success was
``performance >= 0.85`` alone.
"""

from __future__ import annotations

from typing import Any

from gymnasium.envs.registration import register

from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.tasks import TASK_TYPES
from tooltransfer_env.tools import REPLACEMENT_TOOLS, SOURCE_TOOLS

NAMESPACE = "ToolTransfer"
ENTRY_POINT = "tooltransfer_env.envs.tool_transfer:ToolTransferEnv"
TASK_TOOL_ENTRY_POINT = "tooltransfer_env.envs.registration:make_task_tool_env"
VERSION = 2


def _title(name: str) -> str:
    return "-".join(word.capitalize() for word in name.split("-"))


def env_id(task: str, tool: str | None = None) -> str:
    """The id of ``task``, or of a task-tool pair, e.g. ``ToolTransfer/Hook-Mug-v2``."""
    name = _title(task) if tool is None else f"{_title(task)}-{_title(tool)}"
    return f"{NAMESPACE}/{name}-v{VERSION}"


def make_task_tool_env(*, id_tool: str, **kwargs: Any) -> Any:
    """The env of a task-tool id: ``tool=`` may repeat the id's tool, never replace it."""
    tool = kwargs.setdefault("tool", id_tool)
    if tool != id_tool:
        task = kwargs.get("task", "")
        raise ValueError(
            f"{env_id(task, id_tool)} fixes the tool to {id_tool!r}; got tool={tool!r}. "
            f"For another tool use {env_id(task)} with tool={tool!r}"
        )
    return ToolTransferEnv(**kwargs)


make_task_tool_env.metadata = ToolTransferEnv.metadata  # type: ignore[attr-defined]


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
                entry_point=TASK_TOOL_ENTRY_POINT,
                max_episode_steps=task_type.default_episode_steps,
                kwargs={"task": task, "tool": tool, "id_tool": tool},
            )
    return tuple(ids)


ENV_IDS: tuple[str, ...] = _register_all()
"""Every registered id: per task, its task id then its five task-tool ids."""
