"""The compiled fast path of the two QPs of the control step: :class:`FastWholeBodyIK` (the
diff-IK of :mod:`ambit_lab.control.wbik`) and :class:`FastTorqueQP` (the torque QP of
:mod:`ambit_lab.control.torque_qp`).

Same constructors, methods and return types as the Python classes (they subclass them), and
the same solutions to round-off: the extension ``_fastqp`` (``csrc/``: pinocchio's C++ API and
DAQP's C sources, the ones the ``daqp`` Python package is built from) does the same
computations in the same order, in one call per step (one deliberate difference: the torque QP
runs DAQP with its equality reduction off, 4x faster on its 18 equalities; the solution moves by
~1e-11). :func:`available` says whether the extension is built (``make ext``); the Python
classes stay the reference.
"""

from ambit_lab.control.fast.extension import available, build_hint
from ambit_lab.control.fast.measure import FastMeasure
from ambit_lab.control.fast.torque_qp import FastTorqueQP
from ambit_lab.control.fast.wbik import FastWholeBodyIK

__all__ = ["FastMeasure", "FastTorqueQP", "FastWholeBodyIK", "available", "build_hint"]
