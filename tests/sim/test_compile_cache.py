"""The kernels' on-disk cache written by several processes at once (issue 23: the first
run compiles in two, sim/warmup.py): each kernel's index and data files are written
under the cache directory's lock (``_kernels._LockedIndex``), so a signature can never
be paired with another signature's code, as numba's own unlocked writes can pair them.
(That the warm-up's two processes fill one cache that the first then loads, with the
same results, is in test_warmup_parallel.py.)"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any

from numba.core import caching

from circnav_phys.sim._kernels import _LockedIndex, cache_lock
from tests.paths import ROOT


def _index(cls: type, path: Path) -> Any:
    return cls(cache_path=str(path), filename_base="k-1.py311", source_stamp="stamp")


def _race(cls: type, path: Path) -> Any:
    """Writers A and B add signatures ``a`` and ``b`` of one kernel to its files at once,
    in the order that breaks numba's own writes: both read the index before either
    writes it, A writes its index, B its index and data, then A its data. (Each wait
    gives up after a second: with the lock, B cannot read before A is done.) Returns
    the files as a reader sees them after both."""
    a, b = _index(cls, path), _index(cls, path)
    both_read = threading.Barrier(2)
    a_indexed, b_done = threading.Event(), threading.Event()

    def hook(files: Any, me: str) -> None:
        read, write_index, write_data = files._load_index, files._save_index, files._save_data

        def reads() -> Any:
            out = read()
            try:
                both_read.wait(1.0)
            except threading.BrokenBarrierError:
                pass
            return out

        def writes_index(overloads: Any) -> None:
            if me == "b":
                a_indexed.wait(1.0)
            write_index(overloads)
            if me == "a":
                a_indexed.set()

        def writes_data(name: str, data: Any) -> None:
            if me == "a":
                b_done.wait(1.0)
            write_data(name, data)

        files._load_index, files._save_index, files._save_data = reads, writes_index, writes_data

    hook(a, "a")
    hook(b, "b")

    def save_b() -> None:
        b.save("b", "code of b")
        b_done.set()

    threads = [threading.Thread(target=a.save, args=("a", "code of a")),
               threading.Thread(target=save_b)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    return _index(cls, path)


def test_numbas_own_writes_can_pair_a_signature_with_anothers_code(tmp_path):
    """The control: numba's unlocked writes, in that order, leave B's signature naming
    A's code (a call would run the wrong function) and A's entry lost."""
    files = _race(caching.IndexDataCacheFile, tmp_path)
    assert files.load("b") == "code of a"
    assert files.load("a") is None


def test_locked_writes_keep_each_signature_with_its_own_code(tmp_path):
    files = _race(_LockedIndex, tmp_path)
    assert files.load("a") == "code of a"
    assert files.load("b") == "code of b"


def test_the_lock_is_held_across_processes(tmp_path):
    """While this process holds the directory's lock, another process's save waits."""
    code = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from circnav_phys.sim._kernels import _LockedIndex
        files = _LockedIndex(cache_path={str(tmp_path)!r}, filename_base="k-1.py311",
                             source_stamp="stamp")
        print("saving", flush=True)
        start = time.perf_counter()
        files.save("b", "code of b")
        print(time.perf_counter() - start, flush=True)
    """)
    with cache_lock(str(tmp_path)):
        other = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                 text=True)
        assert other.stdout is not None and other.stdout.readline() == "saving\n"
        time.sleep(1.0)
        assert other.poll() is None  # still waiting for the lock
    out, _ = other.communicate(timeout=60)
    assert other.returncode == 0 and float(out) >= 0.9
    assert _index(_LockedIndex, tmp_path).load("b") == "code of b"


_MANY = textwrap.dedent("""
    import sys
    sys.path.insert(0, sys.argv[1])
    from circnav_phys.sim._kernels import _LockedIndex
    files = _LockedIndex(cache_path=sys.argv[2], filename_base="k-1.py311",
                         source_stamp="stamp")
    for i in range(40):
        files.save(f"{sys.argv[3]}{i}", f"code of {sys.argv[3]}{i}")
""")


def test_processes_saving_at_once_keep_every_signature_with_its_code(tmp_path):
    writers = 3
    procs = [subprocess.Popen([sys.executable, "-c", _MANY, str(ROOT), str(tmp_path), w])
             for w in "abcdefgh"[:writers]]
    assert all(p.wait(120) == 0 for p in procs)
    files = _index(_LockedIndex, tmp_path)
    for w in "abcdefgh"[:writers]:
        for i in range(40):
            assert files.load(f"{w}{i}") == f"code of {w}{i}"
