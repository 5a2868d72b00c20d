"""The on-disk JIT cache with modules loaded from a file by path (a plugin file): an entry
that cannot be loaded is a miss, never an error, and such functions are not cached at all
unless their module is importable by its name."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

from sphkit.contract.jit import LockedCacheFile

PLUGIN = textwrap.dedent(
    """
    from sphkit.contract.jit import njit


    @njit
    def sign(x):
        return 1.0 if x >= 0 else -1.0


    @njit
    def twice_sign(x):
        return 2.0 * sign(x)
    """
)

#: Loads ``plugin_file.py`` by path under the name ``b_sign`` (argv: folder, "register" or
#: "plain", "anyway" to cache it even so, as sphkit did before), calls its functions and
#: prints their cache statistics.
BY_PATH = textwrap.dedent(
    """
    import importlib.util, os, sys
    import sphkit.contract.jit
    folder, how = sys.argv[1], sys.argv[2]
    if len(sys.argv) > 3:
        sphkit.contract.jit._importable_by_name = lambda func: True  # cache it anyway
    spec = importlib.util.spec_from_file_location("b_sign", os.path.join(folder, "plugin_file.py"))
    module = importlib.util.module_from_spec(spec)
    if how == "register":
        sys.modules["b_sign"] = module
    spec.loader.exec_module(module)
    assert module.twice_sign(-3.0) == -2.0 and module.sign(2.0) == 1.0
    print("cached" if module.twice_sign._cache.__class__.__name__ == "StableCache" else "not cached",
          sum(module.twice_sign.stats.cache_hits.values()))
    """
)

#: Imports ``plugin_file`` the ordinary way (argv: folder) and prints its cache hits.
BY_NAME = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, sys.argv[1])
    import plugin_file
    assert plugin_file.twice_sign(-3.0) == -2.0 and plugin_file.sign(2.0) == 1.0
    print("cached" if plugin_file.twice_sign._cache.__class__.__name__ == "StableCache" else "not cached",
          sum(plugin_file.twice_sign.stats.cache_hits.values()))
    """
)


def _run(script: Path, *args: str) -> str:
    # the cache on, next to the module (where the test looks for its files)
    env = {k: v for k, v in os.environ.items() if k not in ("SPHKIT_NO_JIT_CACHE", "NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    out = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout.strip().splitlines()[-1]


def _setup(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "plugin_file.py").write_text(PLUGIN)
    by_path, by_name = tmp_path / "by_path.py", tmp_path / "by_name.py"
    by_path.write_text(BY_PATH)
    by_name.write_text(BY_NAME)
    return by_path, by_name


def test_a_module_loaded_by_path_runs_in_every_process_and_leaves_imports_working(tmp_path):
    by_path, by_name = _setup(tmp_path)
    # not importable as b_sign in another process: compiled in each, never cached
    assert _run(by_path, str(tmp_path), "plain") == "not cached 0"
    assert _run(by_path, str(tmp_path), "plain") == "not cached 0"
    # the ordinary import still works, and caches: the second process loads from the cache
    assert _run(by_name, str(tmp_path)) == "cached 0"
    assert _run(by_name, str(tmp_path)) == "cached 1"
    # registered in sys.modules under its name: a process loading it the same way reads it back
    assert _run(by_path, str(tmp_path), "register") == "cached 0"
    assert _run(by_path, str(tmp_path), "register") == "cached 1"
    assert _run(by_path, str(tmp_path), "plain") == "not cached 0"
    assert _run(by_name, str(tmp_path)) == "cached 1"


def test_entries_that_cannot_be_loaded_are_misses(tmp_path):
    """What sphkit used to write for a module loaded by path: entries whose globals are the
    module ``b_sign`` or numba's stand-in ``<dynamic>``, which no later process can import.
    Reading them back is a miss (compiled afresh), in that module and in ordinary imports."""
    by_path, by_name = _setup(tmp_path)
    for _ in range(2):
        assert _run(by_path, str(tmp_path), "plain", "anyway") == "cached 0"
    assert list((tmp_path / "__pycache__").glob("plugin_file.*.nbc"))
    assert _run(by_name, str(tmp_path)) == "cached 0"
    assert _run(by_name, str(tmp_path)) == "cached 1"


class _NeedsAModule:
    """Unpickles by importing a module that does not exist, as numba's entry of a function
    from a module loaded by path does."""

    def __reduce__(self):
        import importlib

        return importlib.import_module, ("no_such_module_of_a_plugin_file",)


def test_a_data_file_that_cannot_be_unpickled_is_a_miss(tmp_path):
    f = LockedCacheFile(cache_path=str(tmp_path), filename_base="loop", source_stamp=("stamp", 1))
    f.save(("a", 0), _NeedsAModule())
    f.save(("b", 0), "code of b")
    f.save(("c", 0), "code of c")
    assert f.load(("a", 0)) is None
    assert f.load(("b", 0)) == "code of b"
    index = f._load_index()
    (tmp_path / index[("c", 0)]).write_bytes(pickle.dumps("code of c")[:5])  # truncated
    assert f.load(("c", 0)) is None
    f.save(("a", 0), "code of a")  # compiled again: the entry is healed
    assert f.load(("a", 0)) == "code of a"


# -- every loop of a built-in scheme can be cached -------------------------------------------


def _dispatchers(obj, found=None, seen=None):
    """The numba dispatchers reachable from ``obj`` through closures, ThreadedLoops and tuples."""
    from numba.core.registry import CPUDispatcher

    from sphkit.contract.jit import ThreadedLoop

    found = {} if found is None else found
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return found
    seen.add(id(obj))
    if isinstance(obj, CPUDispatcher):
        found[id(obj)] = obj
        obj = obj.py_func
    if isinstance(obj, ThreadedLoop):
        for d in (obj.parallel, obj.serial):
            _dispatchers(d, found, seen)
        return found
    if isinstance(obj, tuple):
        for item in obj:
            _dispatchers(item, found, seen)
        return found
    for cell in getattr(obj, "__closure__", None) or ():
        try:
            _dispatchers(cell.cell_contents, found, seen)
        except ValueError:
            pass
    return found


SCHEMES = {
    "standard, XSPH fused, density diffusion": ("symmetric", ("monaghan_artificial", {"alpha": 0.1}), ("xsph", "density_diffusion")),
    "corrected, eq. 15": ("stress_divergence", ("newtonian", {"mu": 1.0}), ("kernel_renormalisation", "gradient_correction")),
    "transport velocity": ("transport_velocity", ("morris_laminar", {"mu": 1.0}), ()),
    "riemann": ("riemann", ("none", {}), ()),
}


def test_every_compiled_loop_of_the_built_in_schemes_has_a_disk_cache():
    """A loop whose closure holds something the cache key cannot fingerprint (an array) is
    compiled afresh in every process: 2.2 s of a 1.4 s drop run at nx 40 (issue 27's
    throughput regression). Every dispatcher of every stage of these schemes is cached."""
    import pytest

    from sphkit.engine.assembly import SchemeParts, assemble
    from sphkit.contract.jit import StableCache
    from sphkit.contract.registry import build_registry

    if os.environ.get("SPHKIT_NO_JIT_CACHE", "") in ("1", "true", "yes"):
        pytest.skip("the disk cache is switched off (SPHKIT_NO_JIT_CACHE)")
    reg = build_registry()
    uncached = []
    for label, (formulation, (visc, vparams), corrections) in SCHEMES.items():
        parts = SchemeParts(
            reg.create("kernel", "cubic_spline"),
            reg.create("eos", "tait", {"c0": 10.0}),
            reg.create("formulation", formulation),
            reg.create("viscosity", visc, vparams),
            [reg.create("correction", c) for c in corrections],
        )
        pipeline = assemble(parts, 2, 1000.0, (0.0, 0.0, 0.0), walls=False, approach=True)
        for stage in pipeline.stages:
            for d in _dispatchers(stage.run).values():
                if not isinstance(d._cache, StableCache):
                    uncached.append(f"{label}: {stage.name}: {d.py_func.__qualname__}")
    assert not uncached, "\n".join(uncached)
