"""RK4 simulator against the matrix exponential; mapaccum path vs Python-loop path."""

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from ricl.ocp.errors import InputError
from ricl.ocp.simulate import BufferedCall, Simulator, evaluate_signals

A = np.array([[0.0, 1.0], [-4.0, -0.4]])


def linear_ode():
    t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    return ca.Function("lin", [t, x, u, p], [ca.mtimes(ca.DM(A), x) + ca.vertcat(0, u + p)])


def test_rk4_matches_expm_and_is_fourth_order():
    x0 = np.array([1.0, 0.0])
    exact = expm(A * 2.0) @ x0
    errs = []
    for dt in (0.02, 0.01):
        sim = Simulator(linear_ode(), dt, chunk=37)  # odd chunk: exercises chaining
        tr = sim.run(x0, int(round(2.0 / dt)))
        errs.append(np.linalg.norm(tr.x[-1] - exact))
        assert tr.t[-1] == pytest.approx(2.0)
    assert errs[1] < 1e-8
    assert 12 < errs[0] / errs[1] < 20  # 2^4 = 16 for a fourth-order method


def test_loop_path_equals_mapaccum_path():
    sim = Simulator(linear_ode(), 1e-3)
    u = np.sin(np.arange(500) * 1e-3)[:, None]
    a = sim.run([0.3, -0.1], 500, u=u, p=[0.2])
    b = sim.run_loop([0.3, -0.1], 500, lambda t, x: np.sin(t), p=[0.2])
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-14)
    np.testing.assert_allclose(a.u, b.u, atol=1e-15)


@pytest.mark.parametrize("chunk", [5000, 37])   # one call, and chained chunks
def test_final_states_equal_the_runs_to_the_bit(chunk):
    sim = Simulator(linear_ode(), 1e-3, chunk=chunk)
    u = np.sin(np.arange(500) * 1e-3)[:, None]
    P = np.array([[0.2], [-0.5], [1.0]])
    X = sim.final_states([0.3, -0.1], 500, t0=0.25, u=u, P=P)
    assert X.shape == (3, 2)
    for row, p in zip(X, P, strict=True):
        np.testing.assert_array_equal(row, sim.run([0.3, -0.1], 500, t0=0.25, u=u, p=p).x[-1])
        np.testing.assert_array_equal(row, sim.final_state([0.3, -0.1], 500, t0=0.25, u=u, p=p))
    assert not np.array_equal(X[0], X[1])


def test_signals_and_save(tmp_path):
    sim = Simulator(linear_ode(), 1e-2, state_names=["pos", "vel"])
    tr = sim.run([1.0, 0.0], 10)
    t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    fn = ca.Function("sig", [t, x, u, p], [x[0] ** 2], ["t", "x", "u", "p"], ["energy"])
    tr.signals.update(evaluate_signals(fn, tr))
    np.testing.assert_allclose(tr.signals["energy"], tr.state("pos") ** 2)
    for suffix in (".npz", ".csv"):
        path = tr.save(tmp_path / f"trace{suffix}")
        assert path.stat().st_size > 0
    data = np.load(tmp_path / "trace.npz")
    np.testing.assert_allclose(data["vel"], tr.state("vel"))


def test_csv_holds_per_step_signals_on_their_interval_start_rows(tmp_path):
    """A signal with one value per step (N, not N + 1, e.g. a filter's status) fills rows 0..N-1;
    the last row is NaN (it made np.column_stack fail, a traceback in `ricl simulate --out x.csv`)."""
    tr = Simulator(linear_ode(), 1e-2, state_names=["pos", "vel"]).run([1.0, 0.0], 10)
    tr.signals["status"] = np.arange(10.0)
    tr.signals["command"] = np.ones((10, 2))
    data = np.genfromtxt(tr.save(tmp_path / "trace.csv"), delimiter=",", names=True)
    assert data.shape == (11,)
    np.testing.assert_array_equal(data["status"][:10], np.arange(10.0))
    assert np.isnan(data["status"][10]) and np.isnan(data["command1"][10])
    # the CSV carries 9 significant digits: a relative rounding of at most 5e-9 (the .npz keeps every bit)
    assert data["vel"][10] == pytest.approx(tr.state("vel")[10], rel=5e-9, abs=0)


def test_decimated_run_equals_every_kth_sample():
    sim = Simulator(linear_ode(), 1e-3, chunk=7)
    u = np.cos(np.arange(600) * 1e-3)[:, None]
    full = sim.run([0.3, -0.1], 600, u=u, p=[0.1])
    dec = sim.run([0.3, -0.1], 600, u=u, p=[0.1], every=50)
    np.testing.assert_allclose(dec.x, full.x[::50], rtol=0, atol=1e-14)
    np.testing.assert_allclose(dec.t, full.t[::50])
    with pytest.raises(InputError):
        sim.run([0.3, -0.1], 600, every=7)


def test_monitor_sees_every_step():
    import casadi as ca

    sim = Simulator(linear_ode(), 1e-3)
    t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    mon = ca.Function("m", [t, x, u, p], [x[0]])
    full = sim.run([1.0, 0.0], 600)
    dec = sim.run([1.0, 0.0], 600, every=100, monitor=mon)
    blocks = full.x[1:, 0].reshape(6, 100)
    np.testing.assert_allclose(dec.signals["monitor_min"].ravel(), blocks.min(axis=1), atol=1e-14)
    np.testing.assert_allclose(dec.signals["monitor_max"].ravel(), blocks.max(axis=1), atol=1e-14)
    one = sim.run([1.0, 0.0], 600, every=1, monitor=mon)   # every step a sample: the monitor at each (not dropped)
    assert np.array_equal(one.signals["monitor_min"].ravel(), full.x[1:, 0])   # the monitor reads the state itself
    assert np.array_equal(one.signals["monitor_max"].ravel(), full.x[1:, 0])


def test_a_diverged_run_is_a_numerical_failure_that_says_when():
    """x' = -k x with k dt = 5 > 2.785 (RK4's stability limit on the real axis): it grows 13.7x a step."""
    from ricl.ocp.errors import NumericalError

    x = ca.SX.sym("x")
    ode = ca.Function("f", [ca.SX.sym("t"), x, ca.SX.sym("u"), ca.SX.sym("p")], [-5000.0 * x])
    sim = Simulator(ode, 1e-3)
    assert np.isfinite(Simulator(ode, 1e-4).run([1.0], 2000).require_finite(1e-4).x).all()
    with pytest.raises(NumericalError, match=r"not finite at t = 0\.\d+ s .*dt = 0\.001 s"):
        sim.run([1.0], 2000).require_finite(1e-3)


def test_cli_does_not_evaluate_claims_on_a_diverged_run(capsys):
    from ricl.verify.cli import main

    assert main(["verify", "ch4-tracking", "--set", "gains.K=1e7", "--set", "horizon=0.1", "--json"]) == 1
    err = capsys.readouterr()
    assert err.out == "" and "ricl: numerical failure: the closed loop diverged" in err.err


@pytest.mark.parametrize("jit", [False, True])
def test_signals_in_the_chain_equal_signals_evaluated_after(jit):
    """Signals computed inside the chained (compiled) step, matrix-valued and sparse ones included, against
    :func:`evaluate_signals` on the same trace; chunks of 37 and 50 steps leave a partial last chunk."""
    t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    sig = ca.Function("sig", [t, x, u, p], [ca.sin(t) * x, ca.mtimes(x, x.T), ca.vertcat(x[0] * p, 0), u * t],
                      ["t", "x", "u", "p"], ["sx", "outer", "sparse", "ut"])
    rng = np.random.default_rng(0)
    U = rng.standard_normal((100, 1))
    for chunk in (37, 50):
        sim = Simulator(linear_ode(), 0.01, chunk=chunk, jit=jit, signals=sig)
        tr = sim.run([1.0, -0.5], 100, u=U, p=[0.3])
        plain = Simulator(linear_ode(), 0.01, chunk=chunk).run([1.0, -0.5], 100, u=U, p=[0.3])
        assert np.abs(tr.x - plain.x).max() <= 1e-14
        after = evaluate_signals(sig, plain, [0.3])
        for name in sig.name_out():
            assert tr.signals[name].shape == after[name].shape
            assert np.abs(tr.signals[name] - after[name]).max() <= 1e-14, name


def test_a_buffered_call_holds_the_contiguous_copies_of_strided_inputs_while_it_runs():
    """A trace kept every k steps holds strided views of t and u, which the call copies to contiguous memory; the
    copies must live until the evaluation has read them (they were once freed first, and a decimated trace's
    signals read t as garbage).  The evaluation here first allocates arrays of the copies' size, which take freed
    memory back."""
    t = ca.SX.sym("t")
    call = BufferedCall(ca.Function("triple", [t], [3.0 * t]).map(50))
    samples = np.arange(100.0)[::2]
    assert not samples.flags.c_contiguous
    run = call._eval

    def crowded():
        _ = [np.full(50, -1.0) for _ in range(20)]
        run()

    call._eval = crowded
    out = np.empty(50)
    call([samples], [out])
    np.testing.assert_array_equal(out, 3.0 * samples)
