"""The Gymnasium environments and their registration (``ToolTransfer/...`` ids)."""

from tooltransfer_env.envs.registration import ENV_IDS, env_id
from tooltransfer_env.envs.tool_transfer import (
    CONTROL_MODES,
    OBS_MODES,
    RENDER_MODES,
    ToolTransferEnv,
)

__all__ = ["CONTROL_MODES", "ENV_IDS", "OBS_MODES", "RENDER_MODES", "ToolTransferEnv", "env_id"]
