"""The on-disk JIT cache key of a composed loop is the same in every process."""

from __future__ import annotations

import subprocess
import sys
import time

from sphkit.contract.jit import LockedCacheFile

CODE = r"""
import numpy as np
import sphkit
from sphkit.numerics.kernel_eval import CompiledKernel
from sphkit.contract.jit import njit_parallel, prange
k = CompiledKernel.build(sphkit.build_registry().create("kernel", "wendland_c2"), 2)
value = k.value
def make(scale):
    def loop(r, out):
        for i in prange(r.shape[0]):
            out[i] = scale * value(r[i], 1.0)
    return njit_parallel(loop)
loop = make(2.0)
from numba.core import types
sig = (types.float64[::1], types.float64[::1])
# both compilations of the loop: the parallel one and its serial copy (sphkit.contract.jit.ThreadedLoop)
print(" ".join(str(d._cache._index_key(sig, d.targetctx.codegen())[2][0]) for d in (loop.parallel, loop.serial)))
"""


def _key(script, seed: str) -> str:
    import os

    env = dict(os.environ, PYTHONHASHSEED=seed)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, check=True)
    return out.stdout.strip().splitlines()[-1]


def test_cache_key_does_not_depend_on_the_process(tmp_path):
    script = tmp_path / "key.py"  # a real file: numba caches nothing defined in `python -c`
    script.write_text(CODE)
    keys = {_key(script, seed) for seed in ("1", "2", "12345")}
    assert len(keys) == 1, keys


CONSTANT_CODE = r"""
import sys
sys.path.insert(0, {folder!r})
from numba.core import types
import frozen_constant
d = frozen_constant.d
d(1.0)
print(d._cache._index_key((types.float64,), d.targetctx.codegen())[2][0])
"""


def test_cache_key_changes_with_a_module_constant_the_code_froze(tmp_path):
    """numba freezes module-level numbers into the machine code; bytecode alone does not
    see them, so a changed constant must still change the key (the source file's digest)."""
    module = tmp_path / "frozen_constant.py"
    script = tmp_path / "key.py"
    script.write_text(CONSTANT_CODE.format(folder=str(tmp_path)))
    keys = []
    for value in ("1.0", "2.0"):
        module.write_text(f"from sphkit.contract.jit import njit\nSCALE = {value}\n\n@njit\ndef d(x):\n    return SCALE * x\n")
        keys.append(_key(script, "1"))
    assert keys[0] != keys[1]


# -- the cache files under concurrent processes ---------------------------------------------

WRITER = r"""
import os, sys, time
from sphkit.contract.jit import LockedCacheFile
f = LockedCacheFile(cache_path=sys.argv[1], filename_base="loop", source_stamp=("stamp", 1))
open(os.path.join(sys.argv[1], "ready-" + sys.argv[2]), "w").close()
while not os.path.exists(os.path.join(sys.argv[1], "go")):
    time.sleep(0.001)
for k in range(int(sys.argv[3])):
    f.save((sys.argv[2], k), f"{sys.argv[2]}-{k}")
"""


def test_two_processes_saving_at_once_lose_no_entry_and_swap_no_code(tmp_path):
    # Two variants of one closure compiled at the same time by two processes: numba's own
    # files numbered both entries alike, losing one and pointing the other at foreign code.
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    count = 60
    writers = [subprocess.Popen([sys.executable, str(script), str(tmp_path), name, str(count)]) for name in ("a", "b")]
    deadline = time.monotonic() + 60
    while not all((tmp_path / f"ready-{name}").exists() for name in ("a", "b")) and time.monotonic() < deadline:
        time.sleep(0.01)
    (tmp_path / "go").touch()  # both start saving together
    assert [w.wait(timeout=120) for w in writers] == [0, 0]
    f = LockedCacheFile(cache_path=str(tmp_path), filename_base="loop", source_stamp=("stamp", 1))
    loaded = {(name, k): f.load((name, k)) for name in ("a", "b") for k in range(count)}
    assert {key: value for key, value in loaded.items() if value != f"{key[0]}-{key[1]}"} == {}


def test_a_data_file_written_under_another_key_is_a_miss(tmp_path):
    f = LockedCacheFile(cache_path=str(tmp_path), filename_base="loop", source_stamp=("stamp", 1))
    f.save(("a", 0), "code of a")
    # what an unlocked writer leaves behind: a second key pointing at the first one's file
    index = f._load_index()
    index[("b", 0)] = index[("a", 0)]
    f._save_index(index)
    assert f.load(("a", 0)) == "code of a"
    assert f.load(("b", 0)) is None
