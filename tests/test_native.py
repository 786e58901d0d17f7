"""The compiled-code cache (ocp/native.py): a per-user private folder, and no library is loaded
unless its SHA-256 is the one ricl recorded when it built it."""

from __future__ import annotations

import os
import shutil
import subprocess
import time

import casadi as ca
import numpy as np
import pytest

from ricl.ocp import native
from ricl.ocp.errors import InputError

pytestmark = pytest.mark.skipif(os.name == "nt" or not (shutil.which("gcc") or shutil.which("cc")),
                                reason="POSIX modes and a C compiler")


def _probe(name="cache_probe"):
    x = ca.SX.sym("x", 2)
    return ca.Function(name, [x], [ca.densify(ca.vertcat(x[0] * x[1], ca.sin(x[0])))])


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("RICL_CACHE_DIR", str(folder))
    return folder


def test_the_cache_is_created_private(cache):
    f = native.NativeFunction(_probe())
    assert f.native
    assert oct(cache.stat().st_mode & 0o777) == oct(0o700)
    # closed forms; the C library's sin and numpy's may differ in the last ulp (1.1e-16), 1e-15 admits that only
    np.testing.assert_allclose(f(np.array([0.5, 2.0])), [1.0, np.sin(0.5)], rtol=1e-15)


def test_a_folder_others_can_write_to_is_refused(cache):
    cache.mkdir(mode=0o700)
    os.chmod(cache, 0o777)
    with pytest.raises(InputError, match="RICL_CACHE_DIR: .*group or others may write.*chmod 700"):
        native.NativeFunction(_probe())


def test_a_folder_of_another_user_is_refused(cache, monkeypatch):
    cache.mkdir(mode=0o700)
    monkeypatch.setattr(os, "getuid", lambda: os.stat(cache).st_uid + 1)
    with pytest.raises(InputError, match="RICL_CACHE_DIR: .*belongs to user id"):
        native.NativeFunction(_probe())


def test_a_replaced_library_is_rebuilt_not_loaded(cache, tmp_path):
    lib = native.compile_library(_probe("cache_probe_swap"))
    record = lib.with_name(lib.name + ".sha256").read_text().strip()
    # a library whose constructor leaves a mark, put where the cached one was
    marker = tmp_path / "constructor-ran"
    src = tmp_path / "evil.c"
    src.write_text('#include <stdio.h>\n__attribute__((constructor)) static void mark(void) '
                   f'{{ FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n')
    subprocess.run([shutil.which("gcc") or shutil.which("cc"), "-shared", "-fPIC", "-o", str(lib), str(src)],
                   check=True)
    assert native._digest_file(lib) != record
    f = native.NativeFunction(_probe("cache_probe_swap"))
    assert f.native and not marker.exists()
    assert native._verified(lib)                      # rebuilt, and its new record matches
    np.testing.assert_allclose(f(np.array([1.0, 3.0])), [3.0, np.sin(1.0)], rtol=1e-15)


def test_a_library_without_its_record_is_rebuilt(cache):
    lib = native.compile_library(_probe("cache_probe_record"))
    lib.with_name(lib.name + ".sha256").unlink()
    before = lib.stat().st_ino
    assert native.compile_library(_probe("cache_probe_record")) == lib
    assert lib.stat().st_ino != before and native._verified(lib)


def test_build_folders_a_killed_compilation_left_are_removed_and_nothing_else(cache, monkeypatch):
    """A compilation killed mid-build (SIGKILL) leaves its temporary build folder in the cache; the process's first
    compilation removes those older than a day, ricl's names only, and keeps a recent one (another process may be
    building in it), a file and its own build's products."""
    cache.mkdir(mode=0o700)
    old = time.time() - native.ABANDONED_BUILD - 60
    made = {}
    for name, is_dir, age in ((".build-killed", True, old), ("tmpkilled", True, old), (".build-now", True, None),
                              ("tmpfile", False, old), ("notes", True, old)):
        made[name] = cache / name
        made[name].mkdir() if is_dir else made[name].write_text("x")
        if age is not None:
            os.utime(made[name], (age, age))
    monkeypatch.setattr(native, "_SWEPT", set())
    lib = native.compile_library(_probe("cache_probe_sweep"))
    assert sorted(p.name for p in made.values() if p.exists()) == [".build-now", "notes", "tmpfile"]
    assert native._verified(lib) and not list(cache.glob(".build-[!n]*"))   # its own build folder removed too


def test_compiling_never_changes_the_working_directory(cache, monkeypatch):
    """Another thread of the user's process, writing files by relative paths while ricl compiles, must not see the
    working directory move into ricl's build folder (and its files deleted with it): the directory is recorded at
    the moment CasADi writes the C file, and after."""
    seen = []
    for cls, method in ((ca.CodeGenerator, "generate"), (ca.Function, "generate")):
        original = getattr(cls, method)

        def recording(self, *args, _original=original, **kwargs):
            seen.append(os.getcwd())
            return _original(self, *args, **kwargs)
        monkeypatch.setattr(cls, method, recording)
    start = os.getcwd()
    x = ca.SX.sym("x", 3)
    assert native.NativeFunction(ca.Function("cwd_probe", [x], [ca.sin(x)])).native
    assert seen and set(seen) == {start} and os.getcwd() == start


def test_an_unusable_cache_folder_is_said_once_and_the_code_still_runs(tmp_path, monkeypatch):
    """RICL_CACHE_DIR naming a file (or a folder this user cannot write): one warning naming it, and the function
    evaluates in CasADi's virtual machine with the same result."""
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    monkeypatch.setenv("RICL_CACHE_DIR", str(blocked))
    monkeypatch.setattr(native, "_SAID", set())
    with pytest.warns(RuntimeWarning, match="cannot use RICL_CACHE_DIR .*a-file") as record:
        f = native.NativeFunction(_probe("unusable_probe"))
        g = native.NativeFunction(_probe("unusable_probe_2"))
    assert len([w for w in record if "cannot use" in str(w.message)]) == 1
    assert not f.native and not g.native
    np.testing.assert_allclose(f([2.0, 3.0]), [6.0, np.sin(2.0)])


def test_a_cached_library_without_its_symbols_is_said_and_the_code_still_runs(cache, tmp_path):
    """A library in the cache with a matching record but not the function's symbols (written by the user, or by
    another build under the same name) is said once, and the function runs in CasADi's virtual machine (a
    traceback before)."""
    lib = native.compile_library(_probe("cache_probe_empty"))
    src = tmp_path / "empty.c"
    src.write_text("int nothing_here(void) { return 0; }\n")
    subprocess.run([shutil.which("gcc") or shutil.which("cc"), "-shared", "-fPIC", "-o", str(lib), str(src)],
                   check=True)
    lib.with_name(lib.name + ".sha256").write_text(native._digest_file(lib) + "\n")
    with pytest.warns(RuntimeWarning, match="lacks its symbols"):
        f = native.NativeFunction(_probe("cache_probe_empty"))
    assert not f.native
    np.testing.assert_allclose(f(np.array([1.0, 3.0])), [3.0, np.sin(1.0)], rtol=1e-15)


def _loop_chain():
    """A chain of 200 RK4 steps of a small nonlinear ODE with what a compiler could fuse or reassociate: sums of
    products and, as a serial arm's kinematics has them, planar rotations [c a - s b, c b + s a] (the pattern GCC's
    vectoriser turns into fused multiply-add-subtracts)."""
    from ricl.ocp.simulate import rk4_step

    x, t = ca.SX.sym("x", 8), ca.SX.sym("t")
    u, p = ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    rhs = []
    for i in range(0, 8, 2):
        c, s = ca.cos(x[(i + 2) % 8]), ca.sin(x[(i + 2) % 8])
        rhs += [c * x[i] - s * x[i + 1] - 0.3 * x[i] + 0.1 * ca.sin(t + i),
                c * x[i + 1] + s * x[i] - 0.2 * x[i + 1] + ca.exp(-x[i] ** 2) * 1e-2]
    ode = ca.Function("probe_ode", [t, x, u, p], [ca.vertcat(*rhs) + ca.sum1(x) * 1e-3])
    return rk4_step(ode, 1e-2).mapaccum("probe_chain", 200)


def test_the_loops_flags_give_the_plain_builds_results_bit_for_bit(cache):
    """FLAGS vectorise for this processor but fuse no multiply-add and reassociate nothing: the chain's states equal
    a -O0 build's exactly (-ffast-math, -ffp-contract=fast, or -march=native without -mno-fma on an FMA processor,
    fail this)."""
    chain = _loop_chain()
    args = [np.linspace(0.1, 0.8, 8), 1e-2 * np.arange(200)[None, :], np.zeros((1, 200)), np.zeros((1, 200))]
    plain = ca.external(chain.name(), str(native.compile_library(chain, flags=("-O0",))))(*args).full()
    tuned = ca.external(chain.name(), str(native.compile_library(chain, flags=native.FLAGS)))(*args).full()
    assert np.array_equal(plain, tuned)
    assert np.array_equal(plain, chain(*args).full())   # and CasADi's virtual machine's


def test_a_compiler_without_march_native_builds_the_portable_library(cache, tmp_path, monkeypatch):
    cc = shutil.which("gcc") or shutil.which("cc")
    wrapper = tmp_path / "cc"
    wrapper.write_text(f'#!/bin/sh\nfor a in "$@"; do [ "$a" = "-march=native" ] && exit 1; done\nexec {cc} "$@"\n')
    wrapper.chmod(0o755)
    monkeypatch.setenv("CC", str(wrapper))
    lib = native.compile_library(_probe("portable_probe"), flags=native.FLAGS)
    f = ca.external("portable_probe", str(lib))
    assert np.allclose(f([2.0, 3.0]).full().ravel(), [6.0, np.sin(2.0)])


def test_a_library_for_this_processor_is_cached_under_its_identity(cache, monkeypatch):
    a = native.compile_library(_probe("cpu_probe"), flags=native.FLAGS)
    monkeypatch.setattr(native, "_processor", lambda: "another processor")
    b = native.compile_library(_probe("cpu_probe"), flags=native.FLAGS)
    c = native.compile_library(_probe("cpu_probe"), flags=("-O2",))
    assert a != b and c not in (a, b)


def _arm_chain(steps: int = 5000):
    """ch3-7dof's closed loop (a 7-joint URDF arm's dynamics under the adaptive impedance law) as its simulator
    compiles it (the RK4 step and its chain of ``steps`` in one library: the same C code, so the compiler's same
    choices), the start and the parameters its run uses."""
    from ricl.ocp.simulate import rk4_step
    from ricl.verify import scenarios, schema
    from ricl.verify.scenarios import urdf_arm

    cfg = schema.parse(scenarios.get("ch3-7dof").resolve([]), urdf_arm.FIELDS)
    arm = urdf_arm.arm_of(cfg)
    ode = urdf_arm._functions(cfg, arm)[0]
    s0 = np.concatenate([cfg["q0"], np.zeros(arm.n + 3), cfg["psi_hat0_scale"] * arm.psi, [0.0, 0.0]])
    step = rk4_step(ode, cfg["dt"])
    p = np.tile(np.r_[0.0, np.asarray(cfg["theta"], float)][:, None], (1, steps))
    return step, step.mapaccum("rk4_chain", steps), [s0, cfg["dt"] * np.arange(steps)[None, :],
                                                     np.zeros((ode.size1_in(2), steps)), p]


def test_the_flags_give_a_7_joint_arms_loop_bit_for_bit(cache):
    """The same on a loop of the size ricl compiles (the 7-joint arm's kinematics, where GCC's vectoriser fused
    multiply-add-subtracts with -march=native alone: ch3-7dof's V moved in its 16th digit)."""
    step, chain, args = _arm_chain()
    out = {}
    for name, flags in (("plain", ("-O0",)), ("tuned", native.FLAGS)):
        lib = str(native.compile_library(step, flags=flags, also=(chain,)))
        out[name] = ca.external(chain.name(), lib)(*args).full()
    assert np.isfinite(out["plain"]).all() and np.array_equal(out["plain"], out["tuned"])
