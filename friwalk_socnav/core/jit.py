"""
The compiled kernels: numba's njit with a fixed signature, IEEE arithmetic, cached on disk.

Compiled is what runs as a recurrence of scalar steps or as small loops over few humans: the
oval field of one human at one point (core/oval.py, with `wrap` and `sinc`), the speed plan's
closed-loop rollout (core/speed_plan.py), the guard's distances of its arcs to the humans
(core/guard.py), the conflict test's closest approaches (core/yielding.py), and the walker's
step and the safety filter's rollouts of it (core/kinematics.py, core/safety_filter.py).
numpy cannot batch a recurrence over time, and its ~1 us per call is more than the few dozen
flops of a step, so in plain Python a rollout of 20 steps costs ~30 us; compiled, ~1 us
(doc/performance.md).

- `kernel(signature)` compiles at import, eagerly (a fixed signature: no stall on the first
  control step; arguments are converted to it, e.g. an int to a float), and caches the machine
  code: the first import on a machine compiles for about 2 s, later ones load the code (a new
  process importing the controller: 0.5 s, `benchmark`'s start-up). The cache is one
  directory per content of core/*.py (CACHE_DIR, named by their hash): numba checks only a
  kernel's own file, so a kernel compiled with another module's kernel inlined (the rollout
  with the oval field) would keep the old code after an edit of that module. It lies in
  core/__pycache__, else under $XDG_CACHE_HOME (~/.cache), or
  under NUMBA_CACHE_DIR when that is set. Where none can be written (a read-only install and no
  writable home), the kernels compile at every start and warn once (CompileEveryStartWarning).
- No fastmath: the arithmetic is the plain Python float arithmetic, same operations in the
  same order; math.hypot may differ from Python's in the last bit (1 ulp).
- Errors keep Python's semantics (error_model 'python': a division by zero raises
  ZeroDivisionError, as the same code does in Python).
- `NUMBA_DISABLE_JIT=1` in the environment runs the same source as plain Python (a debugger,
  coverage); every result is the same but slower.
"""
import hashlib
import os
import shutil
import time
import warnings

import numba
from numba import types

FLOAT = types.float64
"""A float argument or result of a kernel (signatures built from types, not strings)."""
READ_1D = types.Array(types.float64, 1, 'C', readonly=True)
"""A C-contiguous float array (N,) a kernel reads (writable arrays are accepted too)."""
READ_2D = types.Array(types.float64, 2, 'C', readonly=True)
"""A C-contiguous float array (N, M) a kernel reads (writable arrays are accepted too)."""


CORE = os.path.dirname(os.path.abspath(__file__))
STALE_AFTER = 600.0
"""Age [s] after which another content's cache directory is removed."""


class CompileEveryStartWarning(UserWarning):
    """No directory to cache the compiled kernels in: they are compiled at every start."""


def sources_digest(directory=CORE):
    """Hash [hex] of the names and contents of the .py files in `directory` (core/)."""
    digest = hashlib.sha1()
    for name in sorted(os.listdir(directory)):
        if name.endswith('.py'):
            with open(os.path.join(directory, name), 'rb') as source:
                digest.update(name.encode() + b'\0' + source.read() + b'\0')
    return digest.hexdigest()[:16]


def cache_dir(directory=CORE):
    """
    Return the writable directory that caches the kernels of this content of core/, or None.

    numba-<hash> under NUMBA_CACHE_DIR if set, else under core/__pycache__, else under
    $XDG_CACHE_HOME/friwalk_socnav (~/.cache); the other numba-* directories beside it, left by
    earlier contents and untouched for STALE_AFTER, are removed (best effort).
    """
    try:
        name = 'numba-' + sources_digest(directory)
    except OSError:
        return None         # sources not in a directory (a zipped install): nothing to key on
    user = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    bases = ([os.environ['NUMBA_CACHE_DIR']] if os.environ.get('NUMBA_CACHE_DIR') else
             [os.path.join(directory, '__pycache__'), os.path.join(user, 'friwalk_socnav')])
    for base in bases:
        path = os.path.join(base, name)
        try:
            os.makedirs(path, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK | os.X_OK):
            now = time.time()
            for old in os.listdir(base):
                stale = os.path.join(base, old)
                # only when untouched for a while: a process of the earlier content (the
                # sources edited while it ran) may still be writing to it
                if old.startswith('numba-') and old != name and \
                        now - os.path.getmtime(stale) > STALE_AFTER:
                    shutil.rmtree(stale, ignore_errors=True)
            return path
    return None


CACHE_DIR = cache_dir()
_warned: list = []      # one warning per process


def _compile_every_start(reason):
    """Warn (once per process) that the kernels are compiled at every start, and why."""
    if not _warned:
        _warned.append(True)
        warnings.warn(
            f'friwalk_socnav: {reason}; the kernels are compiled at every start (a few '
            'seconds). Set NUMBA_CACHE_DIR to a writable directory to cache them.',
            CompileEveryStartWarning, stacklevel=3)


def kernel(signature):
    """Return a decorator compiling a function of floats (and C-contiguous arrays) at import."""
    def compiled(function):
        if CACHE_DIR is None:
            _compile_every_start('no writable cache directory')
            return numba.njit(signature, cache=False, nogil=True, error_model='python')(function)
        numba_dir, numba.config.CACHE_DIR = numba.config.CACHE_DIR, CACHE_DIR
        try:
            return numba.njit(signature, cache=True, nogil=True, error_model='python')(function)
        except RuntimeError as exc:
            if 'cannot cache' not in str(exc):
                raise
            _compile_every_start(str(exc))
            return numba.njit(signature, cache=False, nogil=True, error_model='python')(function)
        finally:
            numba.config.CACHE_DIR = numba_dir
    return compiled
