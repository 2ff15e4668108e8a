"""A user's teacher that tests hand to the grid as ``--teacher grid_teachers:ExactTeacher``."""

from tooltransfer_env import geometry as geo
from tooltransfer_env.teachers import Correction
from tooltransfer_env.tools import true_transform


class ExactTeacher:
    """Puts the new tooltip exactly where the source tooltip was; leaves transit alone."""

    def begin(self, session):
        self.offset = true_transform(session.task, session.source_tool, session.replacement_tool)

    def correct(self, keyframe):
        if keyframe.constraint == "free":
            return Correction(keyframe.attempted, corrected=False)
        return Correction(geo.compose(keyframe.attempted, self.offset), corrected=True)

    def describe(self):
        return {"kind": "exact-test-teacher"}
