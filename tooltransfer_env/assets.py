"""The one place that resolves paths of the MJCF and mesh assets under ``models/``.

``models/`` sits at the repository's top level and is installed as the package
``tooltransfer_env.models``, so the same code finds the assets in a checkout, in an
editable install and in a built wheel.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from tooltransfer_env import models


def models_dir() -> Path:
    """Directory holding the packaged ``models/`` tree."""
    return Path(str(resources.files(models)))


def model_path(*parts: str) -> Path:
    """Path of an asset under ``models/``; raises ``FileNotFoundError`` naming what exists."""
    path = models_dir().joinpath(*parts)
    if not path.exists():
        parent = path.parent
        listing = sorted(p.name for p in parent.iterdir()) if parent.is_dir() else []
        raise FileNotFoundError(f"no asset {path}; {parent} holds: {', '.join(listing) or '-'}")
    return path


def arm_xml() -> Path:
    """The Jaco2 + gripper MJCF (the robot only, nothing else in its tree)."""
    return model_path("jaco2", "jaco2.xml")


def arm_scene_xml() -> Path:
    """The arm on a table with floor, lights and a workspace camera."""
    return model_path("jaco2", "scene.xml")


def tools_dir() -> Path:
    """Directory with one folder of generated assets per built-in tool."""
    return models_dir() / "tools"
