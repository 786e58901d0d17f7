"""A CasADi Function of one dense vector, compiled to C and called through ctypes.

Calling a ``casadi.Function`` from Python costs ~15-25 us of argument conversion, whatever the
function computes; for per-step calls in a control loop (a safety filter's Lie derivatives)
that is most of the time.  :class:`NativeFunction` generates the function's C code once
(CasADi's code generator), compiles it with the system's C compiler into a shared library kept
in the temporary directory (reused by content hash), and calls it on preallocated numpy buffers
(~1-2 us).  Without a usable compiler it falls back to the CasADi call, with the same results.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

_PTR = ctypes.POINTER(ctypes.c_double)


class NativeFunction:
    """``y = f(x)`` for a Function ``f`` with one input and one output, both dense column vectors.

    ``native`` tells whether the compiled path is in use.  The returned array is a fresh copy.
    """

    def __init__(self, f: ca.Function, *, compile: bool = True, flags: tuple | None = None):
        if f.n_in() != 1 or f.n_out() != 1 or f.size2_in(0) != 1 or f.size2_out(0) != 1:
            raise ValueError("NativeFunction needs one column-vector input and one column-vector output")
        if not (f.sparsity_in(0).is_dense() and f.sparsity_out(0).is_dense()):
            raise ValueError("NativeFunction needs dense input and output (wrap the output in casadi.densify)")
        self.f = f
        self.n_in, self.n_out = f.size1_in(0), f.size1_out(0)
        self.native = False
        if compile:
            try:
                # -O2 for small functions, -O1 for large ones (benchmarks/ has the trade-off)
                big = f.is_a("SXFunction") and f.n_instructions() > 5000
                self._load(compile_library(f, flags=flags or (("-O1",) if big else ("-O2",))))
                self.native = True
            except (OSError, subprocess.CalledProcessError, RuntimeError, FileNotFoundError):
                self.native = False

    def _load(self, lib_path: Path) -> None:
        lib = ctypes.CDLL(str(lib_path))
        name = self.f.name()
        fn = getattr(lib, name)
        int_t = ctypes.c_longlong if getattr(lib, f"{name}_casadi_int_size")() == 8 else ctypes.c_int
        sizes = [int_t() for _ in range(4)]
        getattr(lib, f"{name}_work")(*[ctypes.byref(s) for s in sizes])
        n_arg, n_res, n_iw, n_w = (max(int(s.value), 1) for s in sizes)
        self._in, self._out = np.zeros(self.n_in), np.zeros(self.n_out)
        self._w, self._iw = np.zeros(n_w), (int_t * n_iw)()
        self._arg = (_PTR * n_arg)(self._in.ctypes.data_as(_PTR))
        self._res = (_PTR * n_res)(self._out.ctypes.data_as(_PTR))
        fn.argtypes = [ctypes.POINTER(_PTR), ctypes.POINTER(_PTR), ctypes.POINTER(int_t), _PTR, ctypes.c_int]
        fn.restype = ctypes.c_int
        self._lib, self._fn = lib, fn  # keep the library loaded
        self._w_ptr = self._w.ctypes.data_as(_PTR)

    def __call__(self, x) -> np.ndarray:
        if not self.native:
            return self.f(x).full().ravel()
        self._in[:] = x
        if self._fn(self._arg, self._res, self._iw, self._w_ptr, 0):
            raise RuntimeError(f"{self.f.name()}: evaluation failed")
        return self._out.copy()


def compile_library(f: ca.Function, flags=("-O2",)) -> Path:
    """Generate ``f``'s C code and compile it into a shared library, cached in the temporary
    directory by the content of the code and the flags (a second call only hashes)."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise FileNotFoundError("no C compiler")
    folder = Path(tempfile.gettempdir()) / "ricl_native"
    folder.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as work:
        cwd = os.getcwd()
        os.chdir(work)   # CasADi writes the C file into the working directory
        try:
            f.generate(f"{f.name()}.c")
        finally:
            os.chdir(cwd)
        src = Path(work) / f"{f.name()}.c"
        digest = hashlib.sha256(src.read_bytes() + " ".join(flags).encode()).hexdigest()[:16]
        lib = folder / f"{f.name()}_{digest}.so"
        if not lib.exists():
            tmp = Path(work) / lib.name
            subprocess.run([cc, *flags, "-shared", "-fPIC", "-o", str(tmp), str(src)], check=True,
                           capture_output=True)
            os.replace(tmp, lib)   # atomic: concurrent builders never load a half-written library
    return lib
