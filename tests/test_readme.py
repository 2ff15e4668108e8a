"""Every Python block of the README runs alone, as a reader pasting it would run it.

Each block runs in a fresh interpreter, in a temporary directory holding a copy of
``examples/`` (the README's paths are relative to the repository root), so a block that
needs a name from an earlier block fails here as it would for the reader.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)


def test_the_readme_has_its_examples_and_no_placeholders():
    assert len(BLOCKS) >= 5
    for block in BLOCKS:
        code = "\n".join(line.split("#")[0] for line in block.splitlines())
        assert "..." not in code, f"a README block leaves something out:\n{block}"


@pytest.mark.parametrize("number", range(len(BLOCKS)), ids=lambda n: f"block{n}")
def test_readme_block_runs_alone(number, tmp_path):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    block = BLOCKS[number]
    first = block.lstrip().splitlines()[0]
    # A block that starts with "# name.py" is a module the reader saves under that name.
    module = re.fullmatch(r"# (\w+\.py)", first.strip())
    if module:
        (tmp_path / module.group(1)).write_text(block)
        code = f"import {module.group(1)[:-3]}"
    else:
        code = block
    result = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, f"README block {number} failed:\n{block}\n{result.stderr}"
