"""Hand the C heap's free memory back to the operating system between stages.

Why: NumPy allocates arrays below glibc's mmap threshold from the process
heap, and that threshold grows with every large array freed (up to 32 MiB),
so the chunked element assembly (:func:`pfcmc.fem.elasticity.assemble_stiffness`,
tens of MiB per chunk) leaves hundreds of MiB of freed but fragmented heap in
the resident set. Nothing uses that memory again before the factorisation,
whose own peak comes on top of it. Measured on the full 100 x 150 mm window
at ``standard`` (1.29 M DOFs): resident 849 MiB after the assembly, 481 MiB
after :func:`release_free_heap`, with 396 MiB of live arrays.

:func:`release_free_heap` calls glibc's ``malloc_trim(0)`` (which returns free
pages from the middle of the heap too); on other C libraries it does nothing.
It changes no value anywhere: only what the process holds from the system.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools
import logging

log = logging.getLogger(__name__)


@functools.lru_cache(maxsize=1)
def _trim():
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name or "libc.so.6")
        fn = libc.malloc_trim
    except (OSError, AttributeError):  # not glibc (macOS, Windows, musl): nothing to do
        return None
    fn.argtypes, fn.restype = [ctypes.c_size_t], ctypes.c_int
    return fn


def release_free_heap() -> bool:
    """Return the free C-heap memory to the OS (glibc ``malloc_trim(0)``); True if anything was released."""
    fn = _trim()
    if fn is None:
        return False
    return bool(fn(0))
