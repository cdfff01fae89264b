"""Stage 2, derive: the Euler-Lagrange model of a robot, recorded on a tape of intermediates.

Input: a :class:`~fmugen.model.Model`. Output: :class:`Dynamics` (M, S, c, g, friction, T, U,
J^T F on a tape and as SymPy matrices). Modules: tape, joints, regroup (the inertial parameters
regrouped), spatial, recursions (the tree algorithms), lagrange (:func:`derive`), reference (the
slow oracle the tests compare with), check (:func:`check_mass_matrix`, run by the pipeline
before anything is built); for identification regressor (``tau = Y pi``), base (the base
parameters) and exact (evaluation at rational states, for their exact coefficients).
"""
from __future__ import annotations

from .check import check_mass_matrix
from .joints import Joint, joint_tree
from .lagrange import Dynamics, derive, parameter_values

__all__ = ["Dynamics", "Joint", "check_mass_matrix", "derive", "joint_tree", "parameter_values"]
