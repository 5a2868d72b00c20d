"""Compilation of sphkit's hot loops with numba, with an on-disk cache that works
for closures.

sphkit builds a scheme by composing compiled functions: a pair loop captures the
kernel, the corrections and the viscosity model of its variant as closure
variables. numba's own cache keys a closure on a pickle of its cell contents,
and a captured dispatcher pickles with a random identity, so such a loop would
be recompiled in every process. :class:`StableCache` keys closures instead on a
*fingerprint*: the bytecode, constants and referenced globals of every captured
jitted function, recursively, and the values of captured scalars. A change to a
plugin's function therefore changes the key, and an unchanged configuration
loads from the cache.

Use :func:`njit` for scalar helpers and :func:`njit_parallel` for loops over
particles.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import sys
import threading
import time
import types
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from typing import Any, TypeVar, overload

import numba
from numba.core import event as _numba_event
from numba.core.caching import FunctionCache, IndexDataCacheFile, _cache_log
from numba.core.registry import CPUDispatcher

F = TypeVar("F", bound=Callable[..., Any])

#: How the OpenMP runtime of numba's parallel loops (GNU libgomp) keeps its workers
#: between parallel regions: libgomp's default (``""``: spin for a while, then sleep)
#: unless ``OMP_WAIT_POLICY`` or ``GOMP_SPINCOUNT`` says otherwise. A step runs several
#: short regions with serial work between them; waking a sleeping worker costs
#: 70-130 us on this 2-core machine (``benchmarks/bench_regions.py``), so on an idle
#: machine spinning workers run the speed benchmark's drop 1.4x faster than sleeping
#: ones (``OMP_WAIT_POLICY=PASSIVE``). On a busy machine spinning workers take the cores
#: other processes need (two such runs at once took 3x longer than with sleeping
#: workers): a simulation therefore gives up threads while other processes are busy
#: (:class:`sphkit.contract.cores.CoreShare`), and ``OMP_WAIT_POLICY=PASSIVE`` is the choice for
#: many short runs side by side (the test suite sets it). The runtime reads the
#: variables when it starts, at the first parallel loop.
WAIT_POLICY = os.environ.get("OMP_WAIT_POLICY", "")

#: Set ``SPHKIT_NO_JIT_CACHE=1`` to compile everything afresh (no disk cache).
_CACHE_ENABLED = os.environ.get("SPHKIT_NO_JIT_CACHE", "") not in ("1", "true", "yes")


class _Unfingerprintable(Exception):
    pass


# -- the time spent compiling ------------------------------------------------------------


class _JitClock(_numba_event.Listener):
    """The seconds this process has spent compiling and loading or saving compiled code,
    outermost calls only (a function compiled while compiling another counts once): numba's
    ``numba:compile`` events, and :class:`StableCache`'s loads and saves, which numba does
    outside those events."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self._local = threading.local()

    @contextmanager
    def timed(self) -> Iterator[None]:
        self.on_start(None)
        try:
            yield
        finally:
            self.on_end(None)

    def on_start(self, event: Any) -> None:
        depth = getattr(self._local, "depth", 0)
        if depth == 0:
            self._local.t0 = time.perf_counter()
        self._local.depth = depth + 1

    def on_end(self, event: Any) -> None:
        self._local.depth -= 1
        if self._local.depth == 0:
            self.seconds += time.perf_counter() - self._local.t0


_CLOCK = _JitClock()
_numba_event.register("numba:compile", _CLOCK)


def jit_seconds() -> float:
    """Seconds this process has spent so far compiling, and loading compiled code from the
    disk cache or saving it there: a run's stepping time is its wall time less the change of
    this (the cost of a case does not depend on whether it compiled first)."""
    return _CLOCK.seconds


def fingerprint(obj: Any, _seen: set[int] | None = None) -> str:
    """A deterministic text identifying ``obj`` for cache keys.

    Supports jitted functions (by code, constants, closure and referenced jitted
    globals), plain functions, numbers, strings, booleans, ``None`` and tuples of
    these. Raises ``_Unfingerprintable`` for anything else.
    """
    seen = _seen if _seen is not None else set()
    if isinstance(obj, CPUDispatcher):
        return "D" + _function_fingerprint(obj.py_func, seen)  # type: ignore[arg-type]
    if isinstance(obj, types.FunctionType):
        return "F" + _function_fingerprint(obj, seen)
    if isinstance(obj, bool | int | float | str | bytes | type(None)):
        return f"{type(obj).__name__}:{obj!r}"
    if isinstance(obj, tuple):
        return "T(" + ",".join(fingerprint(o, seen) for o in obj) + ")"
    raise _Unfingerprintable(type(obj).__name__)


def _function_fingerprint(func: types.FunctionType, seen: set[int]) -> str:
    key = id(func)
    if key in seen:  # recursion guard
        return f"<{func.__module__}.{func.__qualname__}>"
    seen.add(key)
    code = func.__code__
    parts = [func.__module__ or "", func.__qualname__, _file_digest(code.co_filename), code.co_code.hex(), _consts(code)]
    if func.__closure__:
        parts.extend(fingerprint(cell.cell_contents, seen) for cell in func.__closure__)
    for name in _global_names(code):
        value = func.__globals__.get(name)
        if isinstance(value, CPUDispatcher):
            parts.append(name + "=" + fingerprint(value, seen))
    return "(" + "|".join(parts) + ")"


_FILE_DIGESTS: dict[str, str] = {}


def _file_digest(path: str) -> str:
    """A digest of the source file a function comes from, so that any change to it (a
    module-level constant the compiled code froze, a helper's body) changes the cache
    key; empty for code without a file."""
    digest = _FILE_DIGESTS.get(path)
    if digest is None:
        try:
            with open(path, "rb") as fh:
                digest = hashlib.sha256(fh.read()).hexdigest()[:16]
        except OSError:
            digest = ""
        _FILE_DIGESTS[path] = digest
    return digest


def _consts(code: types.CodeType) -> str:
    out = []
    for c in code.co_consts:
        out.append(_consts(c) if isinstance(c, types.CodeType) else repr(c))
    return "[" + ",".join(out) + "]"


def _global_names(code: types.CodeType) -> list[str]:
    names = list(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            names.extend(_global_names(c))
    return names


class LockedCacheFile(IndexDataCacheFile):
    """numba's index and data files of one function, safe for concurrent processes.

    numba numbers a new entry's data file after the entries it finds in the index, so
    two processes compiling two variants of one closure at the same time (two cases of a
    study, or the test suite's subprocesses) both pick the same number: one index entry is
    lost and one key points at the other variant's machine code, which then runs silently
    (seen: the gradient correction computing with another scheme's loop). Here a save holds
    an exclusive lock on the index for the whole read-choose-write, a load a shared one,
    and every data file carries its key, so that a file written under any other key (an
    older sphkit's, another process's) is a cache miss, never the wrong code.
    """

    def save(self, key: Any, data: Any) -> None:
        with self._locked(fcntl.LOCK_EX):
            super().save(key, {"sphkit_key": key, "data": data})

    def load(self, key: Any) -> Any:
        """The data saved under ``key``, or ``None`` (a miss, compiled afresh and saved
        again) when there is none or it cannot be read back: a truncated or foreign file,
        or one whose unpickling imports a module this process cannot import (numba rebuilds
        a function's globals by importing its module by name)."""
        try:
            with self._locked(fcntl.LOCK_SH):
                found = super().load(key)
        except Exception as exc:  # noqa: BLE001 - an unreadable entry is a miss, never an error
            _cache_log("[cache] unreadable entry in %r is a miss: %s: %s", self._index_path, type(exc).__name__, exc)
            return None
        if not isinstance(found, dict) or found.get("sphkit_key") != key:
            return None
        return found["data"]

    @contextmanager
    def _locked(self, mode: int) -> Iterator[None]:
        try:
            fd = os.open(self._index_path + ".lock", os.O_RDWR | os.O_CREAT, 0o666)
        except OSError:
            yield  # no cache directory yet (nothing to load), or a read-only one
            return
        try:
            fcntl.flock(fd, mode)
            yield
        finally:
            os.close(fd)


class StableCache(FunctionCache):
    """numba's function cache with closure keys from :func:`fingerprint`, salted with
    the compile options (numba's own key omits them, so a function compiled with
    other options, e.g. fast-math, would load the wrong machine code), and its files
    locked against concurrent processes (:class:`LockedCacheFile`)."""

    def __init__(self, py_func: Any, salt: str = "") -> None:
        super().__init__(py_func)
        self._salt = salt
        self._cache_file = LockedCacheFile(
            cache_path=self._cache_path,
            filename_base=self._impl.filename_base,
            source_stamp=self._impl.locator.get_source_stamp(),
        )

    def load_overload(self, sig: Any, target_context: Any) -> Any:
        """The cached compilation for ``sig``, or ``None`` (numba then compiles and saves
        it again) when the entry cannot be loaded or rebuilt, whatever the reason."""
        with _CLOCK.timed():
            try:
                return super().load_overload(sig, target_context)
            except Exception as exc:  # noqa: BLE001 - an unloadable entry is a miss, never an error
                _cache_log("[cache] cannot load %r from the cache, compiling: %s: %s", self._name, type(exc).__name__, exc)
                return None

    def save_overload(self, sig: Any, data: Any) -> None:
        with _CLOCK.timed():
            super().save_overload(sig, data)

    def _index_key(self, sig: Any, codegen: Any) -> tuple[Any, ...]:
        func = self._py_func
        cells = tuple(c.cell_contents for c in func.__closure__) if func.__closure__ else ()
        text = self._salt + fingerprint(func) + fingerprint(cells)
        digest = hashlib.sha256(text.encode()).hexdigest()
        return (sig, codegen.magic_tuple(), (digest, ""))


def _attach_cache(dispatcher: CPUDispatcher) -> CPUDispatcher:
    if not _CACHE_ENABLED:
        return dispatcher
    try:
        fingerprint(dispatcher.py_func)
        if dispatcher.py_func.__closure__:
            fingerprint(tuple(c.cell_contents for c in dispatcher.py_func.__closure__))
    except _Unfingerprintable:
        return dispatcher  # compiles every process, still correct
    if not all(_importable_by_name(f) for f in _jitted_functions(dispatcher.py_func)):  # type: ignore[arg-type]
        return dispatcher  # its cache entry could not be loaded in another process
    salt = repr(sorted((k, _canonical(v)) for k, v in dispatcher.targetoptions.items()))
    try:
        dispatcher._cache = StableCache(dispatcher.py_func, salt)  # type: ignore[attr-defined]
    except RuntimeError:
        # numba cannot place a cache for functions defined in exec'd code or the REPL
        pass
    return dispatcher


def _jitted_functions(func: types.FunctionType) -> list[types.FunctionType]:
    """``func`` and the Python functions of every jitted function it captures or calls
    through a global, recursively: the modules whose globals its machine code refers to."""
    found: dict[int, types.FunctionType] = {}

    def visit(obj: Any) -> None:
        if isinstance(obj, CPUDispatcher):
            obj = obj.py_func
        if isinstance(obj, tuple):
            for item in obj:
                visit(item)
            return
        if not isinstance(obj, types.FunctionType) or id(obj) in found:
            return
        found[id(obj)] = obj
        for cell in obj.__closure__ or ():
            try:
                visit(cell.cell_contents)
            except ValueError:  # an empty cell
                pass
        for name in _global_names(obj.__code__):
            value = obj.__globals__.get(name)
            if isinstance(value, CPUDispatcher):
                visit(value)

    visit(func)
    return list(found.values())


_IMPORTABLE: dict[tuple[str, str], bool] = {}


def _importable_by_name(func: types.FunctionType) -> bool:
    """Whether a process importing ``func``'s module by its name gets the file ``func``
    comes from.

    numba's cache entry of a function rebuilds the function's globals by importing its
    module by name (``importlib.import_module(func.__module__)``). A module loaded from a
    file by path (``importlib.util.spec_from_file_location("b_sign", path)``, a plugin file)
    and not registered in ``sys.modules`` has a name no import finds: its entries would
    fail to load, and numba, which falls back to a dummy module named ``<dynamic>`` while
    compiling such a function, would write entries that fail to load in every process.
    Such functions compile in every process instead. One registered in ``sys.modules``
    under its name stays cacheable (a process loading it the same way reads the entries
    back; in any other, a closure's entry that needs it is a miss: :class:`StableCache`),
    and so do a script's functions (``__main__``: the script's next run is ``__main__``
    again)."""
    name = func.__module__ or ""
    if name == "__main__":
        return True
    module = sys.modules.get(name)
    if module is not None and getattr(module, "__dict__", None) is func.__globals__:
        if getattr(getattr(module, "__spec__", None), "name", name) != name:
            return False
        filename = getattr(module, "__file__", None)
        try:
            return filename is not None and os.path.samefile(filename, func.__code__.co_filename)
        except OSError:
            return False
    key = (name, func.__code__.co_filename)
    known = _IMPORTABLE.get(key)
    if known is None:
        known = _IMPORTABLE[key] = _finds_file(*key)
    return known


def _finds_file(name: str, filename: str) -> bool:
    """Whether the import system's finders find the module ``name`` at ``filename``."""
    if not name or name.startswith("<"):
        return False
    parent, _, _ = name.rpartition(".")
    if parent:
        package = sys.modules.get(parent)
        path = getattr(package, "__path__", None)
        if path is None:
            return False
    else:
        path = None
    # the finders an import consults, without the shortcut through sys.modules (a module
    # loaded by path may be registered there under a name no import would find)
    for finder in sys.meta_path:
        find_spec = getattr(finder, "find_spec", None)
        if find_spec is None:
            continue
        try:
            spec = find_spec(name, path)
        except Exception:  # noqa: BLE001 - a finder that fails finds nothing
            continue
        if spec is not None:
            origin = spec.origin
            if not origin or not spec.has_location:
                return False
            try:
                return os.path.samefile(origin, filename)
            except OSError:
                return False
    return False


def _canonical(value: Any) -> str:
    """A repr independent of hash seeds (sets and dicts sorted)."""
    if isinstance(value, set | frozenset):
        return "{" + ",".join(sorted(_canonical(v) for v in value)) + "}"
    if isinstance(value, dict):
        return "{" + ",".join(f"{_canonical(k)}:{_canonical(v)}" for k, v in sorted(value.items(), key=lambda kv: repr(kv[0]))) + "}"
    return repr(value)


@overload
def njit(func: F, **options: Any) -> F: ...


@overload
def njit(func: None = None, **options: Any) -> Callable[[F], F]: ...


def njit(func: F | None = None, **options: Any) -> F | Callable[[F], F]:
    """Compile a function in nopython mode, cached on disk.

    Usable bare (``@njit``) or with numba options (``@njit(inline="always")``). To a type
    checker the compiled function has the signature of the Python one, so a pair body
    decorated with it is held to :class:`sphkit.contract.components.PairBody`.
    """
    options.setdefault("error_model", "numpy")

    def wrap(f: F) -> F:
        return _attach_cache(numba.njit(**options)(f))  # type: ignore[return-value]

    return wrap(func) if func is not None else wrap


#: Strict IEEE arithmetic by default. ``SPHKIT_FASTMATH=1`` turns on LLVM fast-math
#: flags for the particle loops (contraction, reassociation, reciprocals,
#: approximate functions, signed zeros ignored; never "nnan"/"ninf", so NaN and
#: Inf still reach the stability watchdog): results then differ at round-off
#: level, and no speed-up was measured on the built-in schemes.
FASTMATH: set[str] | bool = (
    {"nsz", "arcp", "contract", "afn", "reassoc"} if os.environ.get("SPHKIT_FASTMATH", "0") in ("1", "true", "yes") else False
)


def _njit_parallel(func: F, **options: Any) -> Any:
    options.setdefault("parallel", True)
    options.setdefault("fastmath", FASTMATH)
    return njit(func, **options)


def _serial_copy(func: Callable[..., Any], options: dict[str, Any]) -> Any:
    """``func`` compiled without ``parallel`` (``prange`` is then ``range``), cached apart."""
    serial = types.FunctionType(func.__code__, func.__globals__, func.__name__, func.__defaults__, func.__closure__)
    serial.__qualname__ = func.__qualname__ + "_serial"
    serial.__module__ = func.__module__
    serial.__doc__ = func.__doc__
    serial_options = {k: v for k, v in options.items() if k != "parallel"}
    serial_options.setdefault("fastmath", FASTMATH)
    return njit(serial, **serial_options)


class ThreadedLoop:
    """A parallel loop compiled twice, serial and parallel, the version chosen at each
    call by the calling thread's numba thread count: serial on one thread.

    On one thread the parallel version gains nothing and still pays for its region
    (start, scheduling, join); building a small scheme with the parallel versions took
    about twice as long as with the serial ones (docs/benchmarks.md, "Speed round four":
    numba's parallel transforms). Small problems run on one thread
    (:func:`threads_for`), so they compile and run only the serial version. Call it from
    Python; compiled code calls :attr:`parallel` or :attr:`serial`."""

    def __init__(self, func: Callable[..., Any], options: dict[str, Any]) -> None:
        self.parallel = _njit_parallel(func, **options)
        self.serial = _serial_copy(func, options)
        self.py_func = func
        self.__doc__ = func.__doc__
        self.__name__ = func.__name__
        self.__qualname__ = func.__qualname__

    def __call__(self, *args: Any) -> Any:
        loop = self.serial if numba.get_num_threads() == 1 else self.parallel
        return loop(*args)


def njit_parallel(func: F | None = None, **options: Any) -> Any:
    """Like :func:`njit` with ``parallel=True`` (use ``numba.prange`` over particles)
    and the :data:`FASTMATH` flags, as a :class:`ThreadedLoop` (the serial version on
    one thread)."""

    def wrap(f: F) -> ThreadedLoop:
        return ThreadedLoop(f, options)

    return wrap(func) if func is not None else wrap


prange = numba.prange

#: Below this many particles a loop over the particles (no pairs) runs on one thread:
#: it takes microseconds, and starting a parallel region costs more than it saves.
#: How much depends on the wait policy (``benchmarks/bench_regions.py``, 2-core machine):
#: 2-11 us while libgomp's workers still spin (the default), 70-130 us to wake sleeping
#: ones (``OMP_WAIT_POLICY=PASSIVE``). ``SPHKIT_PARTICLE_LOOPS_PARALLEL_FROM`` overrides it.
PARTICLE_LOOPS_PARALLEL_FROM = int(
    os.environ.get("SPHKIT_PARTICLE_LOOPS_PARALLEL_FROM", "50000" if WAIT_POLICY.upper() == "PASSIVE" else "8000")
)


class ParticleLoop(ThreadedLoop):
    """A loop over particles compiled twice, serial and parallel, the version chosen at
    each call by the length of its first argument (:data:`PARTICLE_LOOPS_PARALLEL_FROM`),
    serial on one thread whatever the length. Call it from Python; compiled code calls
    :attr:`parallel` or :attr:`serial`."""

    def __call__(self, first: Any, *args: Any) -> Any:
        parallel = len(first) >= PARTICLE_LOOPS_PARALLEL_FROM and numba.get_num_threads() > 1
        return (self.parallel if parallel else self.serial)(first, *args)


def njit_particles(func: F | None = None, **options: Any) -> Any:
    """Compile a loop over particles (``prange``) as a :class:`ParticleLoop`: on one
    thread below :data:`PARTICLE_LOOPS_PARALLEL_FROM` particles, in parallel above."""

    def wrap(f: F) -> ParticleLoop:
        return ParticleLoop(f, options)

    return wrap(func) if func is not None else wrap

#: Below this many particles a neighbour search runs on one thread: starting and
#: joining a parallel region costs more than it saves, and far more when the cores
#: are busy. ``SPHKIT_PARALLEL_FROM`` overrides it.
PARALLEL_FROM = int(os.environ.get("SPHKIT_PARALLEL_FROM", "2000"))
#: Below this many listed pairs a simulation's loops run on one thread (the work of an
#: evaluation is in its pairs: a Gaussian kernel has twice the cubic spline's).
#: ``SPHKIT_PARALLEL_FROM_PAIRS`` overrides it.
PARALLEL_FROM_PAIRS = int(os.environ.get("SPHKIT_PARALLEL_FROM_PAIRS", "20000"))


@contextmanager
def threads_for(work: int, threshold: int | None = None) -> Iterator[None]:
    """Run the compiled loops of a block on one thread when ``work`` is below
    ``threshold`` (default :data:`PARALLEL_FROM`)."""
    if work >= (PARALLEL_FROM if threshold is None else threshold):
        yield
        return
    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # numba keeps this per calling thread
    try:
        yield
    finally:
        numba.set_num_threads(threads)


def threads_for_pairs(pairs: int) -> AbstractContextManager[None]:
    """The threads a scheme's loops run on for a neighbour list of ``pairs`` listed pairs:
    one below :data:`PARALLEL_FROM_PAIRS` (read at each call), else the calling thread's
    count. The one choice of simulations, rate probes and stage checks alike."""
    return threads_for(pairs, PARALLEL_FROM_PAIRS)
