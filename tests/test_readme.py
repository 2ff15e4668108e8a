"""The README's Python examples run as written (placeholders with ``...`` are skipped)."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def has_placeholder(block: str) -> bool:
    """Whether the code (comments aside) leaves something out with ``...``."""
    return any("..." in line.split("#")[0] for line in block.splitlines())


def python_blocks() -> list[str]:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)
    return [block for block in blocks if not has_placeholder(block)]


def test_readme_examples_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = python_blocks()
    assert len(blocks) >= 4
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)
    assert (tmp_path / "sweep_hammer_mug.npz").exists()
    assert "MeanOffset" in namespace
