"""PySINDy identification of the per-DOF reduced models ``q̈_i = u_i − f_i(q, q̇)``.

No OpenCV or GL here. The public surface:

* :class:`ReducedModelIdentifier` — the estimator (``fit(motion, control=None)``), and
  :class:`Acceptance`, the bounds a phase model must meet to be written as identified;
* :func:`differentiate` and :data:`DERIVATIVE_METHODS` — pysindy's derivative methods;
* :func:`read_control` — ``control.csv`` matched to a motion;
* :func:`write_model` (``model.json`` + plots), :func:`model_document`,
  :func:`equations_text`, :func:`plot_dof`, :func:`refused_phases` — outputs.
"""

from .acceptance import Acceptance
from .control_io import read_control
from .derivatives import DEFAULT_METHOD, differentiate
from .derivatives import METHODS as DERIVATIVE_METHODS
from .identifier import PhaseModel, ReducedModelIdentifier
from .report import equations_text, model_document, plot_dof, refused_phases, write_model

__all__ = [
    "DEFAULT_METHOD",
    "DERIVATIVE_METHODS",
    "Acceptance",
    "PhaseModel",
    "ReducedModelIdentifier",
    "differentiate",
    "equations_text",
    "model_document",
    "plot_dof",
    "read_control",
    "refused_phases",
    "write_model",
]
