"""Headless render errors name the ``MUJOCO_GL`` the process runs with and the fix for it.

Each case runs in a fresh process (mujoco reads ``MUJOCO_GL`` on import) without a display.
"""

import os
import subprocess
import sys
import textwrap

_CASES = textwrap.dedent(
    """
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    import tooltransfer_env
    from tooltransfer_env.envs.tool_transfer import RenderError, ToolTransferEnv

    cases = {
        "pixels": lambda: ToolTransferEnv("hook", obs_mode="pixels"),
        "human": lambda: ToolTransferEnv("hook", render_mode="human"),
        "check_env": lambda: check_env(gym.make("ToolTransfer/Hook-v2").unwrapped),
        "check_env_skipping": lambda: check_env(
            gym.make("ToolTransfer/Hook-v2").unwrapped, skip_render_check=True
        ),
    }
    for name, make in cases.items():
        try:
            make()
            print(name, "no error")
        except RenderError as error:
            print(name, "RenderError:", error)
    """
)


def headless(backend: str) -> dict[str, str]:
    """Each case's outcome with ``MUJOCO_GL=backend`` and no display."""
    environment = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    environment["MUJOCO_GL"] = backend
    done = subprocess.run(
        [sys.executable, "-W", "ignore", "-c", _CASES],
        env=environment,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return dict(line.split(" ", 1) for line in done.stdout.splitlines())


def test_egl_and_check_env_says_to_skip_the_render_check():
    outcome = headless("egl")
    assert outcome["pixels"] == "no error"  # egl renders offscreen
    assert outcome["check_env_skipping"] == "no error"
    for case in ("human", "check_env"):
        text = outcome[case]
        assert text.startswith("RenderError: render_mode='human' opens a MuJoCo viewer window")
        assert "MUJOCO_GL=egl renders offscreen only and opens no window" in text
        assert "check_env(env, skip_render_check=True)" in text
        assert "set MUJOCO_GL=egl" not in text  # it is set already


def test_glfw_without_a_display_says_it_is_set_to_glfw_and_suggests_egl():
    outcome = headless("glfw")
    for case in ("pixels", "human"):
        text = outcome[case]
        assert text.startswith("RenderError: "), text
        assert "MUJOCO_GL is set to 'glfw', which needs a display" in text
        assert "set MUJOCO_GL=egl instead" in text
        assert "MUJOCO_GL is not set" not in text
    assert "there is no display for MUJOCO_GL='glfw'" in outcome["pixels"]
