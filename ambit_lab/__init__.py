"""ambit-lab: a workbench for anticipatory, multimodal body recruitment on humanoids."""

import os

# The control core works on small matrices (6 x 6 LU, 18-62 variable QPs) at 100 Hz: a
# multi-threaded BLAS only adds hand-off cost there, and with every core busy (an oracle pool,
# a second process) its spinning threads made one diff-IK step take 30 ms instead of 0.2 ms.
# One BLAS thread per process unless the user says otherwise (set before numpy loads BLAS).
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
