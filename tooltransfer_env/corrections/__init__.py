"""Corrections: the correction matrix, the oracle that collects it, and the teachers it asks.

- :mod:`~tooltransfer_env.corrections.matrix`: :class:`CorrectionMatrix`, the K×2 poses and
  their metadata, saved as ``.npz``;
- :mod:`~tooltransfer_env.corrections.oracle`: :class:`~.oracle.CorrectionOracle`, the wrapper
  that executes a plan with a replacement tool and pauses at every keyframe;
- :mod:`~tooltransfer_env.corrections.teachers`: the teacher protocol, the simulated profiles
  and ``module:Class`` plug-ins;
- :mod:`~tooltransfer_env.corrections.transit_safety`: moves between poses that keep the tool
  clear of the scene;
- :mod:`~tooltransfer_env.corrections.structure`, :mod:`~.competence`, :mod:`~.synthetic`,
  :mod:`~.plot`: what a matrix's rows say, whether its corrections achieve the task, matrices of
  known structure, and their picture.
"""

from tooltransfer_env.corrections.matrix import (
    FILE_FORMAT,
    FILE_VERSION,
    CorrectionMatrix,
    matrix_file_name,
)

__all__ = ["FILE_FORMAT", "FILE_VERSION", "CorrectionMatrix", "matrix_file_name"]
