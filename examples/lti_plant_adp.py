"""Your own LTI plant: the LQR gain of a DC motor (python-control), computed and then learned by ADP.

The learner of 2.2 is model-free policy iteration ((2.12)-(2.14)): from a stabilising K0 and measured
x, u only, it learns the LQR gain of a plant whose A, B it never sees.
"""

import control
import numpy as np

import ricl
from ricl.controllers.adp import AdpSettings
from ricl.ocp.lti import LinearPlant
from ricl.verify.adp_world import adapt


def main() -> None:
    J, b, Kt, Ra, La = 0.01, 0.1, 0.01, 1.0, 0.5       # inertia, friction, torque constant, armature R, L
    motor = control.ss([[-b / J, Kt / J], [-Kt / La, -Ra / La]], [[0.0], [1 / La]], [[1.0, 0.0]], 0.0)
    Q, R = np.diag([1.0, 0.1]), 1.0                       # states [speed omega, current i], input voltage
    K_ctrl, _, _ = control.lqr(motor, Q, R)
    K, S, E = ricl.lqr(motor, Q, R)                       # unpacks as control.lqr's K, S, E
    sol = ricl.lqr(motor, Q, R)                           # ... and carries ricl's certificates
    print(f"K = {K.ravel()}, control.lqr: {np.asarray(K_ctrl).ravel()}, residual {sol.residual:.1e}, "
          f"Kleinman cross-check {sol.crosscheck['kleinman']:.1e}")
    assert np.allclose(K, K_ctrl, rtol=1e-9, atol=0)
    # the motor is open-loop stable, so K0 = 0 is stabilising; the learner sees only x, u and integrals
    _, result, _ = adapt(LinearPlant.from_control(motor, Q, R), AdpSettings(K0=np.zeros((1, 2))))
    err = np.linalg.norm(result.K - K) / np.linalg.norm(K)
    print(f"learned K = {result.K.ravel()} after {len(result.iterations)} iterations, relative error {err:.1e}")
    assert result.converged and err < 1e-6


if __name__ == "__main__":
    main()
