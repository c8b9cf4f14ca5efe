"""Compiled kernels of the solver's hot path, with the numpy code kept as their reference.

A control step's solve was a few dozen short numpy calls, each costing its dispatch more than
its arithmetic (figures: docs/BENCHMARKS.md, step); a kernel does the
same arithmetic in one compiled call (numba, ``@njit(cache=True)``). They compile on their
first call, once per machine, into numba's disk cache (next to the package, or numba's user
cache dir when that is read-only); a warm process loads them in well under a second,
numba's import included. So they load only once asked for — a solver's second call,
:func:`warm_up` (the live loop, before its first step) — and a one-shot solve (or
``taskstack --help``) never imports numba.

``TASKSTACK_KERNELS=numpy`` in the environment (or :func:`set_enabled`) runs the numpy code
instead: the reference ``tests/hlp/test_kernels.py`` holds the kernels against;
``TASKSTACK_KERNELS=numba`` uses the kernels from the first solve on (``auto``, the default:
as above).
"""

from __future__ import annotations

import os
import time
from types import ModuleType

_CHOICE = os.environ.get("TASKSTACK_KERNELS", "auto").strip().lower()  # auto | numba | numpy
_enabled = _CHOICE != "numpy"
_module: ModuleType | None = None
# Loading (numba's import and the cache) costs more than a one-shot solve saves: the
# kernels are loaded once something asks for them (a Solver's second call, warm_up,
# set_enabled), or from the first solve on with TASKSTACK_KERNELS=numba.
_wanted = _CHOICE == "numba"


def enabled() -> bool:
    """True when the solver runs the compiled kernels (False: the numpy reference)."""
    return _enabled


def set_enabled(flag: bool) -> None:
    """Run the compiled kernels (True) or the numpy reference (False) from the next call on."""
    global _enabled, _wanted
    _enabled = bool(flag)
    _wanted = _wanted or _enabled


def want() -> None:
    """Load the kernels at their next use (a solver that will be called again asks)."""
    global _wanted
    _wanted = True


def compiled() -> ModuleType | None:
    """The kernels' module (imported on first use), or None when the numpy path is chosen or
    nothing has asked for the kernels yet (:func:`want`)."""
    global _module
    if not _enabled or not _wanted:
        return None
    if _module is None:
        _module = _load()
    return _module


def _load() -> ModuleType:
    """Import the kernels' modules, their disk cache dropped first if their sources changed
    (:mod:`._stale`)."""
    import sys
    from pathlib import Path

    from taskstack.hlp.kernels import (  # noqa: F401 - imported for their kernels
        _hqp_refresh,
        _lp,
        _stale,
        _wlp,
    )

    here = Path(__file__).parent
    mods = [m for name, m in sorted(sys.modules.items()) if name.startswith(f"{__name__}._")]
    _stale.drop_if_changed(mods, here.glob("*.py"), "hlp_kernels")
    return _lp


def cached() -> bool:
    """True when every kernel has its index in numba's disk cache (a warm start loads them in
    well under a second; False: the next :func:`warm_up` compiles, seconds). Imports numba."""
    _load()
    from taskstack.hlp.kernels import _hqp_refresh, _lp, _wlp

    kernels = (*_lp.KERNELS, *_wlp.KERNELS, *_hqp_refresh.KERNELS)
    return all(os.path.exists(k._cache._cache_file._index_path) for k in kernels)


def warm_up() -> float:
    """Load every kernel from the disk cache, compiling what is not cached yet (the first run
    on a machine); returns the time it took [s]. A no-op with the numpy reference chosen."""
    t0 = time.perf_counter()
    want()
    mod = compiled()
    if mod is not None:
        from taskstack.hlp.kernels import _wlp

        mod.warm_up()
        _wlp.warm_up()
    return time.perf_counter() - t0
