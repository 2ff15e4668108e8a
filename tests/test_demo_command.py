"""``tooltransfer-demo``: the arm tracks seeded IK targets and saves a picture."""

import matplotlib.image

from tooltransfer_env import tracking_demo


def test_demo_tracks_targets_and_saves_a_picture(tmp_path, capsys):
    picture = tmp_path / "demo.png"
    worst_mm = tracking_demo.run(targets=3, seed=1, picture=picture, size=96)
    assert worst_mm < 5.0
    assert matplotlib.image.imread(picture).shape[:2] == (96, 96)
    output = capsys.readouterr().out
    assert "max error" in output and f"saved {picture}" in output
