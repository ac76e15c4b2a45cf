"""Compiled kernels of the world step (numba), beside the readable code they mirror.

The paper's laws stay readable in :mod:`circnav_phys.laws.leader` and
:mod:`circnav_phys.laws.follower`, the ray-cast sensor in :mod:`circnav_phys.sim.raycast`, the
graph rules in :mod:`circnav_phys.sim.topology` and the swept contact test in
:mod:`circnav_phys.sim.contacts`; the modules here do the same maths on plain arrays for all
agents at once (no scenario objects inside), and the tests compare each against its
readable twin on random states. ``published.py`` twins the other published laws
(:mod:`circnav_phys.laws.gvf_circle`, :mod:`~circnav_phys.laws.lgvf`,
:mod:`~circnav_phys.laws.cyclic_pursuit`) one agent at a time, for the world's
Python-law path.

Kernels are compiled on first use and cached on disk (``cache=True``: next to the
sources, or in numba's user cache directory when the package directory is read-only),
so the compile cost is paid once per install: :func:`circnav_phys.sim.warmup.warm_up` compiles
the kernels a scenario needs, in two processes where there are two cores, and reports how
long it took and whether the cache served it. Several processes may fill one cache at
once: each kernel's cache files are written under the directory's lock
(:class:`_LockedIndex`).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from numba.core import caching, types
from numba.core.registry import CPUDispatcher

__all__ = ["cache_lock", "jit"]

F = TypeVar("F", bound=Callable[..., Any])

_HERE = Path(__file__).resolve().parent


def _package_stamp() -> str:
    """A hash of every kernel module's source. numba stamps a cached function with its
    own file only, so a kernel that calls one in another module would keep the callee's
    old code after that module changed; every kernel here is stamped with all of them."""
    digest = hashlib.sha256()
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


_STAMP = _package_stamp()


class _Kernels:
    """Cache locator behaviour for this package's kernels (numba's locators otherwise)."""

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:
        if Path(py_file).resolve().parent != _HERE:
            return None  # not a kernel of ours: numba's own locators decide
        return super().from_function(py_func, py_file)  # type: ignore[misc]

    def get_source_stamp(self) -> str:
        return _STAMP


class _UserProvided(_Kernels, caching.UserProvidedCacheLocator):
    """``NUMBA_CACHE_DIR``, when the user sets it (numba's own rule)."""


class _InTree(_Kernels, caching.InTreeCacheLocator):
    """Next to the sources (``_kernels/__pycache__``), where writable."""


class _UserWide(_Kernels, caching.UserWideCacheLocator):
    """numba's user-wide cache directory, for a read-only installation."""


# numba's extension point for cache locators: ours first, for our files only, in numba's
# own order of preference.
caching.CacheImpl._locator_classes[:0] = [_UserProvided, _InTree, _UserWide]

#: The lock file in a cache directory: one writer at a time (:class:`_LockedIndex`).
LOCK_NAME = "circnav-kernels.lock"


@contextlib.contextmanager
def cache_lock(directory: str) -> Iterator[None]:
    """Hold the cache directory's write lock (an exclusive ``flock`` on its
    :data:`LOCK_NAME`; where ``fcntl`` is missing, no lock: numba's own behaviour)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    with open(os.path.join(directory, LOCK_NAME), "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class _LockedIndex(caching.IndexDataCacheFile):
    """numba's index and data files of one kernel, written so that processes compiling
    into the same cache at once (:mod:`circnav_phys.sim.warmup` compiles in two) cannot
    mix them up. numba reads the index, picks the first free data file number, writes
    the index, then the data, with no lock: two processes adding two signatures of one
    kernel at once both pick number 1, and the index can then name the other
    signature's code for a signature (a wrong function called, or a crash). Here the
    read-pick-write is under the directory's lock, and the data file is written before
    the index names it (a reader never finds an entry whose file is not there yet)."""

    def save(self, key: Any, data: Any) -> None:
        with cache_lock(self._cache_path):
            overloads = self._load_index()
            name = overloads.get(key)
            if name is None:
                taken = set(overloads.values())
                name = next(n for n in map(self._data_name, itertools.count(1))
                            if n not in taken)
            self._save_data(name, data)
            if overloads.get(key) != name:
                overloads[key] = name
                self._save_index(overloads)


class _Cache(caching.FunctionCache):
    """numba's cache of one kernel, with :class:`_LockedIndex` as its files."""

    def __init__(self, py_func: Any) -> None:
        super().__init__(py_func)
        self._cache_file = _LockedIndex(cache_path=self._cache_path,
                                        filename_base=self._impl.filename_base,
                                        source_stamp=self._impl.locator.get_source_stamp())


class _Kernel(CPUDispatcher):
    """numba's dispatcher, except that a call from another kernel with a constant argument
    (``f(x, 0)``) compiles ``f`` for the argument's type (int64), not for the literal
    (``Literal[int](0)``). numba would otherwise compile, and cache, one more copy of
    ``f`` and of everything it calls for each constant it is called with: 20 of the 91
    kernel signatures a run compiled were such copies (issue 23). The code is the same either
    way: a constant argument is converted to the parameter's type at the call."""

    def get_call_template(self, args, kws):  # type: ignore[no-untyped-def]
        args = tuple(types.unliteral(a) for a in args)
        kws = {k: types.unliteral(v) for k, v in kws.items()}
        return super().get_call_template(args, kws)

    def enable_caching(self) -> None:
        self._cache = _Cache(self.py_func)


def jit(fn: F) -> F:
    """Compile ``fn`` with the kernels' options: cached on disk; IEEE division (x / 0
    gives inf or nan, as numpy and the readable laws' explicit ``_div`` do) instead of
    raising; no fast-math, so the floating-point operations are the ones written, in
    the order written. (What ``numba.njit(cache=True, error_model="numpy", nogil=True)``
    makes, with :class:`_Kernel` as the dispatcher.)"""
    kernel = _Kernel(fn, targetoptions={"nopython": True, "error_model": "numpy",
                                        "nogil": True})
    kernel.enable_caching()
    return kernel  # type: ignore[return-value]
