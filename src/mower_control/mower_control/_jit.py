"""The one place that configures numba for the per-step kernels.

Every step function of the core (a control law, the observer, the plant's integrator) is
written once, in plain Python over floats and numpy arrays, and marked ``@kernel``. That one
source runs two ways:

- **Interpreted**, in the ROS nodes: a node calls the kernel as the Python function it is. A
  node therefore never imports numba, which saves about 120 MB resident per process (numba and
  LLVM, then the loaded machine code) and the cache load at start-up; one call costs a few
  microseconds, well inside a 1 ms step.
- **Compiled**, in the offline simulator and the benchmarks: their loops are decorated with
  ``compiled_loop``, which first makes every kernel callable from nopython code
  (``numba.extending.register_jitable``) and then compiles the loop, kernels included.
- A process that runs a whole simulation in one place (the composed graph with the simulated
  plant) may choose speed over memory: after ``compile_in_this_process()``, the objects that
  call a kernel per step (``SpeedController``, ``KinematicController``, the plant node) get
  its compiled form through ``runtime`` (about 10 % faster lockstep on two cores) for the
  120 MB numba costs. Nodes of their own, and a robot's wheel loop, stay interpreted.

``fastmath`` is off in the compiled path and the kernels use only IEEE operations and libm
functions (``math.exp``, ``math.tanh``, ``**`` through ``pow``), which CPython calls too, so both
ways give the same bits: tests/core/test_kernel_paths.py checks every kernel on random
inputs and tests/ros/test_graph_equals_offline.py checks whole runs. Where the two differ is
on errors: interpreted, a division by zero or a math domain error raises, where numba would
return inf or nan. The nodes pass a kernel only inputs that ``guards.py`` found finite and
plausible, and the kernels divide only by validated, non-zero constants.
"""

from __future__ import annotations

import hashlib
import inspect
import os
import sys
import tempfile
from typing import Callable, Final, TypeVar

F = TypeVar('F', bound=Callable)

# numba's options of the compiled kernels and of the loops that call them: IEEE-exact.
FASTMATH: Final = False
ERROR_MODEL: Final = 'numpy'

KERNELS: list[Callable] = []
_callable_from_numba = False


def kernel(fn: F) -> F:
    """Mark ``fn`` as a per-step kernel; it stays a plain Python function (see module doc)."""
    KERNELS.append(fn)
    if _callable_from_numba:
        _register(fn)
    return fn


def _register(fn: Callable) -> None:
    from numba.extending import register_jitable
    register_jitable(fastmath=FASTMATH, error_model=ERROR_MODEL)(fn)


_compiled_here = False
_dispatchers: dict[Callable, Callable] = {}


def compile_in_this_process() -> None:
    """From now on ``runtime`` gives compiled kernels in this process (see the module doc)."""
    global _compiled_here
    _compiled_here = True


def runtime(fn: F, *example: object) -> F:
    """The kernel ``fn`` as this process runs it: itself (interpreted), or after
    ``compile_in_this_process`` its compiled form, compiled (or loaded from the cache) now by
    a call with ``example`` arguments, so that no step of a run waits for the compiler."""
    if not _compiled_here:
        return fn
    if fn not in _dispatchers:
        compiled = compiled_loop(fn)       # the same options and cache as the offline loops
        if example:
            compiled(*example)
        _dispatchers[fn] = compiled
    return _dispatchers[fn]  # type: ignore[return-value]


def _use_cache_of_these_kernels() -> None:
    """Point numba's cache at a folder named by the kernels' source.

    numba checks a cached loop against the loop's own file only, so a loop compiled with an
    older kernel would be loaded after that kernel changed (and the simulator would no longer
    run the nodes' code). The folder is named by a hash of every file that defines a kernel
    (their constants included); it must be set before numba is imported. A cache folder the
    user chose (``NUMBA_CACHE_DIR``) is left alone.
    """
    if 'NUMBA_CACHE_DIR' in os.environ or 'numba' in sys.modules:
        return
    digest = hashlib.sha256()
    for path in sorted({inspect.getsourcefile(k) or '' for k in KERNELS}):
        with open(path, 'rb') as source:
            digest.update(source.read())
    os.environ['NUMBA_CACHE_DIR'] = os.path.join(
        tempfile.gettempdir(), f'mower-numba-{os.getuid()}-{digest.hexdigest()[:16]}')


def compiled_loop(fn: Callable) -> Callable:
    """Compile an offline loop (cached) after making every kernel callable from it."""
    global _callable_from_numba
    _use_cache_of_these_kernels()
    from numba import njit
    if not _callable_from_numba:
        for k in KERNELS:
            _register(k)
        _callable_from_numba = True
    return njit(cache=True, fastmath=FASTMATH, error_model=ERROR_MODEL)(fn)
