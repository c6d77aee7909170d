"""Test-session set-up.

One BLAS thread: the suite's matrices are small, and on a shared two-core
machine OpenBLAS's default threads make each SVD ten times slower.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
