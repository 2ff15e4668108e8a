"""CorrectionMatrix: validation, bit-exact save/load, clear errors, atomic saves."""

import json

import numpy as np
import pytest

from tooltransfer_env import geometry as geo
from tooltransfer_env.corrections import CorrectionMatrix


def random_poses(rng, k):
    return geo.make_pose(rng.uniform(-0.5, 0.5, (k, 3)), geo.random_quat(rng, k))


def full_matrix(seed=0, k=8):
    rng = np.random.default_rng(seed)
    return CorrectionMatrix(
        random_poses(rng, k),
        random_poses(rng, k),
        task="sweep",
        source_tool="paintbrush",
        replacement_tool="mug",
        keyframe_times=np.sort(rng.uniform(0, 10, k)),
        corrected_mask=rng.random(k) < 0.5,
        constraints=tuple(rng.choice(["position", "orientation", "free"], k)),
        reachable=rng.random(k) < 0.9,
        teacher={"profile": "paper", "position_sigma": 0.003, "nested": {"a": [1, 2.5]}},
        seed=seed,
    )


def test_construction_copies_and_freezes_arrays():
    rng = np.random.default_rng(1)
    original, corrected = random_poses(rng, 4), random_poses(rng, 4)
    matrix = CorrectionMatrix(original, corrected)
    original[0, 0] = 99.0
    assert matrix.original[0, 0] != 99.0
    assert len(matrix) == 4
    with pytest.raises(ValueError):
        matrix.corrected[0, 0] = 1.0
    assert matrix.keyframe_times is None and matrix.constraints is None and matrix.seed is None


def _with_nan(poses):
    poses = poses.copy()
    poses[2, 1] = np.nan
    return poses


def _with_long_quat(poses):
    poses = poses.copy()
    poses[1, 3:] *= 1.001
    return poses


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda kw: {"original": np.zeros((0, 7)), "corrected": np.zeros((0, 7))}, "K >= 1"),
        (lambda kw: {"original": np.zeros((3, 6))}, r"shape \(K, 7\)"),
        (lambda kw: {"corrected": None}, "shape"),
        (lambda kw: {"corrected": _with_nan(kw["corrected"])}, r"NaN or inf in rows \[2\]"),
        (lambda kw: {"corrected": _with_long_quat(kw["corrected"])}, "not unit length"),
        (lambda kw: {"corrected": kw["corrected"][:3]}, "same number of keyframes"),
        (lambda kw: {"keyframe_times": [0.0, 1.0, 2.0]}, r"shape \(4,\)"),
        (lambda kw: {"keyframe_times": [0.0, 2.0, 1.0, 3.0]}, "non-decreasing"),
        (lambda kw: {"corrected_mask": [1, 0, 1, 0]}, "booleans"),
        (
            lambda kw: {"constraints": ("position", "free", "tip", "free")},
            "valid constraint labels",
        ),
        (lambda kw: {"constraints": ("position",)}, "sequence of 4 labels"),
        (lambda kw: {"constraints": 3}, "sequence of 4 labels"),
        (lambda kw: {"teacher": ["paper"]}, "must be a dict"),
        (lambda kw: {"teacher": {"sigma": object()}}, "JSON-serializable"),
        (lambda kw: {"teacher": {"sigma": float("nan")}}, "JSON-serializable"),
        (lambda kw: {"seed": 1.5}, "seed must be an int"),
        (lambda kw: {"task": 3}, "task must be a string"),
    ],
)
def test_invalid_matrices_raise_clear_errors(change, message):
    rng = np.random.default_rng(2)
    kwargs = {"original": random_poses(rng, 4), "corrected": random_poses(rng, 4)}
    with pytest.raises(ValueError, match=message):
        CorrectionMatrix(**{**kwargs, **change(kwargs)})


def test_save_load_is_bit_exact(tmp_path):
    matrix = full_matrix()
    path = matrix.save(tmp_path / "sweep.npz")
    loaded = CorrectionMatrix.load(path)
    assert loaded == matrix and loaded.equals(matrix)
    for name in ("original", "corrected", "keyframe_times", "corrected_mask", "reachable"):
        assert getattr(loaded, name).tobytes() == getattr(matrix, name).tobytes()
        assert getattr(loaded, name).dtype == getattr(matrix, name).dtype
    assert loaded.constraints == matrix.constraints
    assert loaded.teacher == {
        "profile": "paper",
        "position_sigma": 0.003,
        "nested": {"a": [1, 2.5]},
    }
    minimal = CorrectionMatrix(matrix.original, matrix.corrected)
    assert CorrectionMatrix.load(minimal.save(tmp_path / "minimal.npz")) == minimal
    assert sorted(p.name for p in tmp_path.iterdir()) == ["minimal.npz", "sweep.npz"]


def test_equality_sees_every_bit():
    matrix = full_matrix()
    corrected = matrix.corrected.copy()
    corrected[0, 0] = np.nextafter(corrected[0, 0], np.inf)
    changed = CorrectionMatrix(matrix.original, corrected, **_metadata(matrix))
    assert changed != matrix
    relabelled = CorrectionMatrix(
        matrix.original, matrix.corrected, **{**_metadata(matrix), "task": "hook"}
    )
    assert relabelled != matrix
    assert CorrectionMatrix(matrix.original, matrix.corrected, **_metadata(matrix)) == matrix


def _metadata(matrix):
    return {
        name: getattr(matrix, name)
        for name in (
            "task",
            "source_tool",
            "replacement_tool",
            "keyframe_times",
            "corrected_mask",
            "constraints",
            "reachable",
            "teacher",
            "seed",
        )
    }


def test_truncated_and_corrupt_files_give_clear_errors(tmp_path):
    path = full_matrix().save(tmp_path / "m.npz")
    data = path.read_bytes()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="truncated or corrupt"):
        CorrectionMatrix.load(truncated)
    corrupt = tmp_path / "corrupt.npz"
    flipped = bytearray(data)
    start = data.index(b"original.npy") + 200  # inside the first array's payload
    flipped[start : start + 8] = b"\xff" * 8
    corrupt.write_bytes(bytes(flipped))
    with pytest.raises(ValueError, match="truncated or corrupt"):
        CorrectionMatrix.load(corrupt)
    with pytest.raises(FileNotFoundError):
        CorrectionMatrix.load(tmp_path / "missing.npz")


def test_file_with_non_unit_quaternions_is_rejected(tmp_path):
    matrix = full_matrix()
    good = tmp_path / "good.npz"
    matrix.save(good)
    with np.load(good) as archive:
        arrays = {name: archive[name] for name in archive.files}
    arrays["corrected"] = arrays["corrected"].copy()
    arrays["corrected"][3, 3:] *= 1.01
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    with pytest.raises(ValueError, match="not unit length"):
        CorrectionMatrix.load(bad)
    arrays["metadata"] = np.array(json.dumps({"format": "something else", "version": 1}))
    np.savez(bad, **arrays)
    with pytest.raises(ValueError, match="not a valid correction-matrix file"):
        CorrectionMatrix.load(bad)


def test_failed_save_leaves_no_partial_file(tmp_path, monkeypatch):
    matrix = full_matrix()
    target = tmp_path / "m.npz"

    def write_half_then_fail(stream, **arrays):
        stream.write(b"PK\x03\x04 partial archive")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", write_half_then_fail)
    with pytest.raises(OSError, match="disk full"):
        matrix.save(target)
    assert list(tmp_path.iterdir()) == []

    monkeypatch.undo()
    matrix.save(target)
    before = target.read_bytes()
    monkeypatch.setattr(np, "savez", write_half_then_fail)
    with pytest.raises(OSError, match="disk full"):
        full_matrix(seed=5).save(target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]


def test_corrected_rows_follow_the_mask_or_else_the_rows_whose_pose_changed():
    original = np.tile([0.1, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0], (4, 1))
    corrected = original.copy()
    corrected[1, 0] += 0.01  # moved 1 cm
    corrected[2, 3:] = geo.quat_from_axis_angle([0.0, 0.0, 1.0], 0.1)  # turned 0.1 rad
    corrected[3, 2] += 1e-14  # below UNCHANGED: float noise, no correction
    by_pose = CorrectionMatrix(original, corrected)
    assert by_pose.changed_rows().tolist() == [False, True, True, False]
    assert by_pose.corrected_rows().tolist() == [False, True, True, False]
    mask = np.array([True, True, False, False])
    by_mask = CorrectionMatrix(original, corrected, corrected_mask=mask)
    assert by_mask.corrected_rows().tolist() == mask.tolist()
    assert by_mask.changed_rows().tolist() == [False, True, True, False]
