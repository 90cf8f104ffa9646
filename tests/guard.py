"""Arrays that end at an unreadable page: a read one element past the end is a segfault (the
test crashes) instead of a silent read of neighbouring memory."""

import ctypes
import mmap

import numpy as np

_PAGE = mmap.PAGESIZE
_libc = ctypes.CDLL(None, use_errno=True)
_libc.mprotect.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
_KEEP: list = []  # the mappings stay alive as long as the test process


def guarded(values: np.ndarray) -> np.ndarray:
    """A float64 copy of ``values`` whose last element is the last readable word before a
    PROT_NONE page."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    nbytes = values.nbytes
    pages = -(-max(nbytes, 1) // _PAGE)
    m = mmap.mmap(-1, (pages + 1) * _PAGE)
    base = ctypes.addressof(ctypes.c_char.from_buffer(m))
    if _libc.mprotect(base + pages * _PAGE, _PAGE, 0) != 0:  # PROT_NONE
        raise OSError(ctypes.get_errno(), "mprotect failed")
    out = np.frombuffer(m, dtype=np.float64, count=values.size,
                        offset=pages * _PAGE - nbytes)
    out[:] = values
    _KEEP.append(m)
    return out
