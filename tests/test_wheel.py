"""A wheel built from the repository installs outside the checkout and loads the arm scene."""

import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

LOAD_SCENE = """
import pathlib, mujoco, tooltransfer_env
from tooltransfer_env import assets
package = pathlib.Path(tooltransfer_env.__file__).resolve()
assert "site-packages" in str(package), package
model = mujoco.MjModel.from_xml_path(str(assets.arm_scene_xml()))
print("loaded", package.parent, model.nq, model.nu)
"""


@pytest.mark.slow
def test_wheel_installs_in_fresh_virtualenv_and_loads_arm_scene(tmp_path):
    wheel_dir = tmp_path / "wheel"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(wheel_dir),
            str(REPO),
        ],
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    (wheel,) = wheel_dir.glob("tooltransfer_env-*.whl")
    env_dir = tmp_path / "venv"
    # System site-packages provide the (large) dependencies; the package itself must come
    # from the wheel, which the script checks by its path.
    venv.EnvBuilder(system_site_packages=True, with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    subprocess.run(
        [str(python), "-m", "pip", "install", "--no-deps", "--no-index", str(wheel)],
        check=True,
        capture_output=True,
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    result = subprocess.run(
        [str(python), "-I", "-c", LOAD_SCENE],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    assert str(env_dir) in result.stdout
    assert "loaded" in result.stdout
