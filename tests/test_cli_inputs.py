"""Every console program checks its input before any work: one-line errors, exit 2.

``tooltransfer-export``, ``tooltransfer-teach`` and ``tooltransfer-demo`` with bad options,
each run for real (in process, or as a subprocess where the traceback or the port matters);
the files they write get the user's umask.
"""

import json
import os
import socket
import stat
import subprocess
import sys

import minari
import numpy as np
import pytest

from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.datasets import minari as export

# -- tooltransfer-export ------------------------------------------------------------------------


def export_error(capsys, *argv: str) -> str:
    """The one line ``tooltransfer-export`` prints for ``argv``; it must exit 2."""
    with pytest.raises(SystemExit) as exit_:
        export.main(list(argv))
    assert exit_.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("tooltransfer-export: error: ")
    return lines[0]


@pytest.mark.parametrize(
    ("seeds", "message"),
    [
        ("-1", "--seeds must be integers >= 0 (e.g. 0,1,2); got -1"),
        ("", "--seeds needs at least one seed"),
        ("0,0", "--seeds lists 0 more than once (each would be run and counted twice); give each"),
        ("a", "--seeds must be integers >= 0 (e.g. 0,1,2); got a"),
    ],
)
def test_export_bad_seeds(tmp_path, capsys, seeds, message):
    out = tmp_path / "out"
    line = export_error(capsys, "demos", "--seeds", seeds, "--out", str(out))
    assert message in line
    assert not out.exists()


def test_export_unknown_task_lists_the_valid_ones(tmp_path, capsys):
    line = export_error(capsys, "demos", "--tasks", "push", "--out", str(tmp_path / "o"))
    assert line.endswith("unknown task 'push'; valid tasks: hammer, hook, sweep")


def test_export_unknown_teacher_lists_the_valid_ones(tmp_path, capsys):
    line = export_error(capsys, "corrections", "--teacher", "nobody", "--out", str(tmp_path))
    assert "unknown teacher 'nobody'; valid teachers: minimal-effort" in line


def test_export_out_that_is_a_file_or_below_a_file(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    line = export_error(capsys, "demos", "--out", str(afile))
    assert line.endswith(f"--out {afile} is a file; give a folder (created if missing)")
    below = afile / "sub" / "out"
    line = export_error(capsys, "demos", "--out", str(below))
    assert line.endswith(f"--out {below} lies below {afile}, which is a file")


def test_export_unwritable_out(capsys):
    # /sys refuses new folders even to root (a chmod'ed folder would not stop root).
    line = export_error(capsys, "demos", "--out", "/sys/tooltransfer-export-test")
    assert "cannot create --out /sys/tooltransfer-export-test: " in line
    assert line.endswith("give a place you can write")


def test_export_error_has_no_traceback_as_a_program(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "tooltransfer_env.datasets.minari", "demos", "--seeds", "0,0"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "tooltransfer-export: error: --seeds lists 0 more than once (each would be run and "
        "counted twice); give each once; got 0,0"
    )


def test_export_default_teacher_is_the_grids():
    from tooltransfer_env.corrections.teachers import DEFAULT_TEACHER

    assert export.parse_args(["corrections"]).teacher == DEFAULT_TEACHER == "minimal-effort"


def test_export_rerun_skips_finished_datasets_and_needs_overwrite_for_others(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "elsewhere"))
    out = tmp_path / "out"
    argv = ["demos", "--tasks", "hammer", "--tools", "hammer,mug", "--out", str(out)]
    export.main(argv)
    hammer, mug = (out / export.demos_id("hammer", tool) for tool in ("hammer", "mug"))
    assert (hammer / export.DONE_FILE).exists() and (mug / export.DONE_FILE).exists()
    capsys.readouterr()
    # A rerun after an export cut short (mug's dataset never started): hammer's is skipped.
    stamp = (hammer / export.DONE_FILE).stat().st_mtime_ns
    for path in sorted(mug.rglob("*"), reverse=True):
        path.rmdir() if path.is_dir() else path.unlink()
    mug.rmdir()
    export.main(argv)
    printed = capsys.readouterr().out
    assert f"skipping {export.demos_id('hammer', 'hammer')}: finished" in printed
    assert f"wrote 1 datasets under {out}:\n  {export.demos_id('hammer', 'mug')}" in printed
    assert (hammer / export.DONE_FILE).stat().st_mtime_ns == stamp
    # An unfinished dataset (killed while writing) or other seeds: refused before any work.
    (mug / export.DONE_FILE).unlink()
    line = export_error(capsys, *argv)
    assert "1 dataset(s) left unfinished or made with other options" in line
    assert line.endswith("pass --overwrite to replace them, or use another --out")
    line = export_error(capsys, *argv, "--seeds", "1")
    assert "2 dataset(s) left unfinished or made with other options" in line
    export.main([*argv, "--seeds", "1", "--overwrite"])
    assert os.environ["MINARI_DATASETS_PATH"] == str(tmp_path / "elsewhere")
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(out))
    for tool in ("hammer", "mug"):
        dataset = minari.load_dataset(export.demos_id("hammer", tool))
        assert [episode.id for episode in dataset.iterate_episodes()] == [0]
        done = json.loads((out / export.demos_id("hammer", tool) / export.DONE_FILE).read_text())
        assert done == {"randomize": True, "seeds": [1]}


# -- files written with the user's umask --------------------------------------------------------


def test_saved_correction_matrix_gets_the_users_umask(tmp_path):
    poses = np.tile([0.4, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], (2, 1))
    matrix = CorrectionMatrix(poses, poses.copy())
    previous = os.umask(0o022)
    try:
        matrix.save(tmp_path / "m.npz")
        os.umask(0o077)
        matrix.save(tmp_path / "private.npz")
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "m.npz").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "private.npz").stat().st_mode) == 0o600


# -- tooltransfer-teach -------------------------------------------------------------------------


def program_error(capsys, main, prog: str, *argv: str) -> str:
    with pytest.raises(SystemExit) as exit_:
        main(list(argv))
    assert exit_.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"{prog}: error: ")
    return lines[0]


def teach_error(capsys, *argv: str) -> str:
    from tooltransfer_env.apps import teach

    return program_error(capsys, teach.main, "tooltransfer-teach", *argv)


def test_teach_refuses_a_negative_seed(tmp_path, capsys):
    line = teach_error(capsys, "--seed", "-1", "--out", str(tmp_path / "m.npz"))
    assert line.endswith("--seed must be an integer >= 0; got -1")


def test_teach_refuses_an_out_in_a_missing_or_unwritable_folder(tmp_path, capsys):
    missing = tmp_path / "nowhere" / "m.npz"
    line = teach_error(capsys, "--out", str(missing), "--port", "0")
    assert line.endswith(
        f"folder {missing.parent} does not exist; create it first or give another path"
    )
    line = teach_error(capsys, "--out", "/sys/m.npz", "--port", "0")
    assert "cannot write into /sys (--out /sys/m.npz): " in line
    line = teach_error(capsys, "--out", str(tmp_path), "--port", "0")
    assert line.endswith(f"--out {tmp_path} is a folder; give a file name")


def test_teach_refuses_a_busy_port_instead_of_moving(tmp_path, capsys):
    with socket.create_server(("127.0.0.1", 0)) as busy:
        port = busy.getsockname()[1]
        line = teach_error(capsys, "--port", str(port), "--out", str(tmp_path / "m.npz"))
    assert f"--port {port} on 127.0.0.1 is not free" in line
    assert line.endswith("pass another --port (0: any free port)")
    assert not list(tmp_path.iterdir())  # nothing served, nothing written


def test_browser_teacher_refuses_a_taken_port_too():
    from tooltransfer_env.apps.teach import BrowserTeacher

    with socket.create_server(("127.0.0.1", 0)) as busy:
        teacher = BrowserTeacher("127.0.0.1", busy.getsockname()[1])
        with pytest.raises(ValueError, match="is taken"):
            teacher._start_server()
    assert teacher.server is None


# -- tooltransfer-demo --------------------------------------------------------------------------


def demo_error(capsys, *argv: str) -> str:
    from tooltransfer_env.apps import demo

    return program_error(capsys, demo.main, "tooltransfer-demo", *argv)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--seed", "-1"], "--seed must be an integer >= 0; got -1"),
        (["--targets", "0"], "--targets must be an integer >= 1; got 0"),
        (["--size", "0"], "--size must be in 1..480 pixels; got 0"),
        (["--size", "5000"], "--size must be in 1..480 pixels; got 5000"),
        (["--picture", "demo.xyz"], "unknown picture format 'xyz'; valid formats: "),
        (["--picture", "nowhere/demo.png"], "folder nowhere does not exist"),
        (["--picture", "/sys/demo.png"], "cannot write into /sys (--picture /sys/demo.png)"),
        (["--video", "run.avi"], "--video run.avi must be an .mp4 file"),
        (["--video", "nowhere/run.mp4"], "folder nowhere does not exist"),
    ],
)
def test_demo_bad_options(tmp_path, capsys, monkeypatch, options, message):
    monkeypatch.chdir(tmp_path)
    assert message in demo_error(capsys, *options)
    assert not list(tmp_path.iterdir())
