"""A CasADi Function of one dense vector, compiled to C and called through ctypes.

Calling a ``casadi.Function`` from Python costs ~15-25 us of argument conversion, whatever the
function computes; for per-step calls in a control loop (a safety filter's Lie derivatives)
that is most of the time.  :class:`NativeFunction` generates the function's C code once
(CasADi's code generator), compiles it with the system's C compiler into a shared library kept
in a per-user cache (:func:`cache_folder`, reused by content hash), and calls it on preallocated
numpy buffers (~1-2 us).  Without a usable compiler it falls back to the CasADi call, with the
same results.

A library is loaded only from a folder owned by this user and closed to writes by anyone else,
and only if its SHA-256 equals the one recorded when ricl built it; a library that differs is
rebuilt, never loaded.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import stat
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

from .errors import InputError

_PTR = ctypes.POINTER(ctypes.c_double)


class NativeFunction:
    """``y = f(x)`` for a Function ``f`` with one input and one output, both dense column vectors.

    ``native`` tells whether the compiled path is in use.  The returned array is a fresh copy.

    Parameters
    ----------
    f : casadi.Function
        One dense column-vector input, one dense column-vector output.
    compile : bool, optional
        Compile ``f`` to C (default); ``False`` evaluates it in CasADi's virtual machine.
    flags : tuple of str, optional
        Compiler flags (default :data:`FLAGS`).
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
                self._load(compile_library(f, flags=flags or FLAGS))
                self.native = True
            except AttributeError as exc:   # a cached library without this function's symbols
                say_once(f"ricl: the compiled library for {f.name()} lacks its symbols ({exc}); it runs in CasADi's "
                          f"virtual machine instead, slower (clear the folder {cache_folder()} to rebuild it)")
                self.native = False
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


class CacheUnusable(OSError):
    """The compiled-code cache folder cannot be created or written (the code then runs, slower, without it)."""


_SAID: set = set()


def say_once(message: str) -> None:
    """``message`` as a RuntimeWarning, the first time it is said in this process.

    Parameters
    ----------
    message : str
        What to say (ricl's messages begin "ricl:").
    """
    if message not in _SAID:
        _SAID.add(message)
        warnings.warn(message, RuntimeWarning, stacklevel=3)


def cache_folder() -> Path:
    """The per-user folder of compiled libraries: ``$RICL_CACHE_DIR`` if set, else ``ricl/native`` in
    the platform's user cache directory ($XDG_CACHE_HOME or ~/.cache; ~/Library/Caches on macOS;
    %LOCALAPPDATA% on Windows).  Created with mode 0700; refused (:class:`InputError` on
    ``RICL_CACHE_DIR``) unless this user owns it and nobody else can write to it.  One that cannot be made or
    written is said once (:func:`say_once`) and raised as :class:`CacheUnusable`, an OSError its callers fall
    back on."""
    env = os.environ.get("RICL_CACHE_DIR")
    if env:
        folder = Path(env)
    elif sys.platform == "darwin":
        folder = Path.home() / "Library" / "Caches" / "ricl" / "native"
    elif os.name == "nt":
        folder = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local") / "ricl" / "native"
    else:
        folder = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ricl" / "native"
    try:
        if folder.exists() and not folder.is_dir():
            raise NotADirectoryError(f"{folder} is not a folder")
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        if not os.access(folder, os.W_OK | os.X_OK):
            raise PermissionError(f"no permission to write to {folder}")
    except OSError as exc:   # said here, once, for every caller that then falls back (an OSError to each)
        where = "RICL_CACHE_DIR" if env else "the user cache folder"
        message = (f"ricl: cannot use {where} {folder} for compiled code ({exc.strerror or exc}); controllers and "
                   "loops run in CasADi's virtual machine instead, slower (set RICL_CACHE_DIR to a private folder "
                   "you can write to)")
        say_once(message)
        raise CacheUnusable(message) from None
    why = _not_private(folder)
    if why:
        raise InputError("RICL_CACHE_DIR", f"ricl loads no compiled code from {folder}: {why}; make it private "
                         f"(chmod 700 '{folder}', owned by you) or set RICL_CACHE_DIR to a private folder")
    return folder


def _not_private(path: Path) -> str | None:
    """Why ``path`` is not this user's alone (None: it is): another owner, or writable by group or others."""
    if os.name == "nt":   # no POSIX owner and mode bits; the user's profile folder is private by default
        return None
    st = path.stat()
    if st.st_uid != os.getuid():
        return f"it belongs to user id {st.st_uid}, not to you ({os.getuid()})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"group or others may write to it (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _digest_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _verified(lib: Path) -> bool:
    """``lib`` exists, is this user's alone and has the SHA-256 recorded when ricl built it."""
    record = lib.with_name(lib.name + ".sha256")
    try:
        return (_not_private(lib) is None and _not_private(record) is None
                and record.read_text().strip() == _digest_file(lib))
    except (OSError, UnicodeDecodeError):
        return False


def _flags() -> tuple[str, ...]:
    """The flags of every library ricl compiles (:data:`FLAGS`): optimised, and on x86-64 vectorised for this
    processor, but with no instruction that fuses a multiply and an add (-mno-fma, -mno-fma4, -mno-avx512f: GCC's
    vectoriser forms fused multiply-add-subtracts even under -ffp-contract=off) and no -ffast-math, so that the
    results are the generated code's IEEE operations in its order, bit for bit those of a plain -O0 build
    (tests/test_native.py compares them); -fno-math-errno lets sqrt be the instruction (errno is never read)."""
    if platform.machine().lower() in ("x86_64", "amd64"):
        return ("-O3", "-march=native", "-mno-fma", "-mno-fma4", "-mno-avx512f", "-ffp-contract=off", "-fno-math-errno")
    return ("-O3", "-ffp-contract=off", "-fno-math-errno")


#: the compiler flags (:func:`_flags`); a library built for this processor (-march=native) is cached under the
#: processor's identity (:func:`_processor`), and a compiler that refuses the processor's flags builds without them
FLAGS = _flags()


@functools.cache
def _processor() -> str:
    """The processor -march=native builds for: its model and feature flags (Linux), else what platform says."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            lines = [ln for ln in fh.read(1 << 16).splitlines() if ln.startswith(("model name", "flags", "Features"))]
        if lines:
            return "\n".join(sorted(set(lines)))
    except OSError:
        pass
    return f"{platform.machine()} {platform.processor()}"


def compile_library(f: ca.Function, flags=FLAGS, also: tuple[ca.Function, ...] = ()) -> Path:
    """Generate ``f``'s C code and compile it into a shared library, cached in :func:`cache_folder`
    by the content of the code and the flags (a second call hashes the code and the library).  A
    cached library whose SHA-256 differs from the one recorded at build time is rebuilt.  The
    functions ``also`` go into the same library (one compiler run; load each by its name).

    Parameters
    ----------
    f : casadi.Function
        The library's main function (its name is the library's symbol).
    flags : tuple of str, optional
        Compiler flags (default :data:`FLAGS`).
    also : tuple of casadi.Function, optional
        Further functions compiled into the same library.
    """
    folder = cache_folder()
    with _build_folder(folder) as work:
        # the C file goes to the build folder by the generator's prefix: the process's working directory, which
        # other threads may be using, is never changed
        cg = ca.CodeGenerator(f"{f.name()}.c")
        for g in (f, *also):
            cg.add(g)
        cg.generate(str(Path(work)) + os.sep)
        return _built(Path(work) / f"{f.name()}.c", flags, folder)


def compile_source(name: str, source: str, flags=FLAGS) -> Path:
    """The C text ``source`` compiled into a shared library named ``name``, cached as :func:`compile_library`'s.

    Parameters
    ----------
    name : str
        The library's name (its file's stem, before the digest).
    source : str
        The C source.
    flags : tuple of str, optional
        Compiler flags (default :data:`FLAGS`).
    """
    folder = cache_folder()
    with _build_folder(folder) as work:
        src = Path(work) / f"{name}.c"
        src.write_text(source, encoding="utf-8")
        return _built(src, flags, folder)


#: a build folder in the cache older than this [s] was left by a compilation killed before it could remove it
ABANDONED_BUILD = 24 * 3600.0


def _build_folder(folder: Path) -> tempfile.TemporaryDirectory:
    """A temporary build folder in the cache ``folder``; the first call of a process for that folder also removes the
    build folders a killed compilation left there (older than :data:`ABANDONED_BUILD`: no compilation takes a day;
    "tmp*" are the names ricl's earlier versions gave them)."""
    if str(folder) not in _SWEPT:
        _SWEPT.add(str(folder))
        now = time.time()
        for old in (*folder.glob(".build-*"), *folder.glob("tmp*")):
            try:
                if old.is_dir() and not old.is_symlink() and now - old.stat().st_mtime > ABANDONED_BUILD:
                    shutil.rmtree(old, ignore_errors=True)
            except OSError:
                pass
    return tempfile.TemporaryDirectory(prefix=".build-", dir=folder)


_SWEPT: set = set()


def _built(src: Path, flags, folder: Path) -> Path:
    """The library of the C file ``src`` in ``folder``: the cached one if verified, else compiled next to ``src``
    and moved in (record first)."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise FileNotFoundError("no C compiler")
    native = "-march=native" in flags
    key = " ".join(flags) + (_processor() if native else "")
    digest = hashlib.sha256(src.read_bytes() + key.encode()).hexdigest()[:16]
    lib = folder / f"{src.stem}_{digest}.so"
    if not _verified(lib):
        tmp = src.with_name(lib.name)
        try:
            subprocess.run([cc, *flags, "-shared", "-fPIC", "-o", str(tmp), str(src)], check=True,
                           capture_output=True)
        except subprocess.CalledProcessError:
            if not native:
                raise
            portable = [x for x in flags if not x.startswith("-m")]   # a compiler without the processor's flags
            subprocess.run([cc, *portable, "-shared", "-fPIC", "-o", str(tmp), str(src)], check=True,
                           capture_output=True)
        record = src.with_name(lib.name + ".sha256")
        record.write_text(_digest_file(tmp) + "\n")
        # atomic, record first: a concurrent reader sees an old pair, a new pair, or a mismatch it rebuilds
        os.replace(record, lib.with_name(lib.name + ".sha256"))
        os.replace(tmp, lib)
        if not _verified(lib):   # another builder replaced it in between: ours is as good, so retry once
            raise RuntimeError(f"{lib}: the library changed while it was built")
    return lib
