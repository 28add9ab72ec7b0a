"""
The compiled kernels: numba's njit with a fixed signature, IEEE arithmetic, cached on disk.

Compiled is what runs as a recurrence of scalar steps: the oval field of one human at one point
(core/oval.py), the speed plan's closed-loop rollout (core/speed_plan.py) and the guard's
distances of its arcs to the humans (core/guard.py). numpy cannot
batch a recurrence over time, and its ~1 us per call is more than the few dozen flops of a step,
so in plain Python a rollout of 20 steps costs ~30 us; compiled, ~1 us (doc/performance.md).

- `kernel(signature)` compiles at import, eagerly (a fixed signature: no stall on the first
  control step; arguments are converted to it, e.g. an int to a float), and caches the machine
  code beside the module (__pycache__, else numba's user cache, NUMBA_CACHE_DIR): the first
  import on a machine compiles for a few seconds, later ones load in milliseconds. Where no
  cache can be written (a read-only install and no writable home), it compiles at every start
  instead and warns once (CompileEveryStartWarning).
- No fastmath: the arithmetic is the plain Python float arithmetic, same operations in the
  same order; math.hypot may differ from Python's in the last bit (1 ulp).
- Errors keep Python's semantics (error_model 'python': a division by zero raises
  ZeroDivisionError, as the same code does in Python).
- `NUMBA_DISABLE_JIT=1` in the environment runs the same source as plain Python (a debugger,
  coverage); every result is the same but slower.
"""
import warnings

import numba
from numba import types

FLOAT = types.float64
"""A float argument or result of a kernel (signatures built from types, not strings)."""
READ_1D = types.Array(types.float64, 1, 'C', readonly=True)
"""A C-contiguous float array (N,) a kernel reads (writable arrays are accepted too)."""
READ_2D = types.Array(types.float64, 2, 'C', readonly=True)
"""A C-contiguous float array (N, M) a kernel reads (writable arrays are accepted too)."""


class CompileEveryStartWarning(UserWarning):
    """No directory to cache the compiled kernels in: they are compiled at every start."""


_warned: list = []      # one warning per process


def kernel(signature):
    """Return a decorator compiling a function of floats (and C-contiguous arrays) at import."""
    def compiled(function):
        try:
            return numba.njit(signature, cache=True, nogil=True, error_model='python')(function)
        except RuntimeError as exc:
            if 'cannot cache' not in str(exc):
                raise
            if not _warned:
                _warned.append(True)
                warnings.warn(
                    f'friwalk_socnav: {exc}; the kernels are compiled at every start (a few '
                    'seconds). Set NUMBA_CACHE_DIR to a writable directory to cache them.',
                    CompileEveryStartWarning, stacklevel=2)
            return numba.njit(signature, cache=False, nogil=True, error_model='python')(function)
    return compiled
