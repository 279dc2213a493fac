"""The one place that configures numba for the per-step kernels.

Every step function of the core is compiled with ``njit(cache=True)``: the ROS nodes call
the compiled function once per message and the offline simulator calls the very same
function inside its compiled loop, so both execute identical machine code. ``fastmath`` is
off so results are IEEE-exact and reproducible.
"""

from numba import njit as _njit


def kernel(fn):
    """Compile ``fn`` as a cached, IEEE-exact numba kernel."""
    return _njit(cache=True, fastmath=False, error_model='numpy')(fn)
