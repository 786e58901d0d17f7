r"""The learner's model of a chapter-3 trial: the closed loop of :mod:`ricl.verify.ch3_loop` with the
environment's numbers and the arm's Psi identified from the runs' measurements.

What a robot records in a trial (:class:`ricl.verify.ch3_loop.Measurement`: x, f, q, q', tau) fits

* the environment: :meth:`ricl.ocp.force_field.RadialField.identify` (or ``Wall.identify``) from the
  contact forces, given only the environment's kind;
* Psi of Property 3: :meth:`ricl.ocp.arm.TwoLinkArm.identify`, least squares on the joint equation
  (3.2), given only the kinematics (l1, l2, g) that the controller's regressor needs anyway.

The model then runs the same compiled loop, arm plus adaptive impedance controller (3.25)-(3.35)
from the controller's own initial state, in the identified environment with the identified Psi,
so that it predicts how the tracking error z of (3.33) reacts to contact at any theta.  It never
reads the trial's environment numbers or its arm's Psi: they reach the loop only as run-time
parameters, and here those are the fitted ones.
"""

from __future__ import annotations

import functools
import weakref
from dataclasses import dataclass

import numpy as np

from ricl.ocp.errors import InputError
from ricl.ocp.force_field import RadialField, Wall
from ricl.verify.parts.arm_trial import ArmTrial


@dataclass(frozen=True)
class Fitted:
    """What the runs so far identify: the environment (None before any contact: no force in the
    model) and the arm's Psi (minimum norm, see :meth:`ricl.ocp.arm.TwoLinkArm.identify`)."""

    environment: object | None
    psi: np.ndarray

    def __str__(self) -> str:
        env = self.environment
        if env is None:
            where = "no contact yet"
        elif isinstance(env, Wall):
            where = f"wall at {env.position:.6g} m along axis {env.axis}, stiffness {env.stiffness:.6g} N/m"
        else:
            where = (f"radial field, centre [{env.center[0]:.6g}, {env.center[1]:.6g}] m, radius {env.radius:.6g} m, "
                     f"K_E {env.stiffness:.6g} N/m")
        psi = ", ".join(f"{v:.6g}" for v in self.psi)
        return f"{where}; Psi [{psi}] (the minimum-norm one of those giving the same M, C, G)"


class TrialModel:
    """V(theta) predicted from identified numbers, for the structure of ``trial``."""

    def __init__(self, trial: ArmTrial):
        env = trial.setup.environment
        self._trial = trial
        self._fit = functools.partial(Wall.identify, axis=env.axis) if isinstance(env, Wall) else RadialField.identify
        self._no_force = np.zeros(env.parameters().size)   # zero stiffness (both kinds)
        self._rows = weakref.WeakKeyDictionary()   # record -> its regression rows (TwoLinkArm.regression_rows)

    def identify(self, records) -> Fitted | None:
        """The environment and Psi that explain ``records`` (the measurements of every run so far);
        None when Psi is undetermined (no run with five finite samples)."""
        st = self._trial.setup
        for r in records:   # a run's rows once, not after every later run
            if r not in self._rows:
                self._rows[r] = st.arm.regression_rows(r.q, r.qd, r.tau, r.f, st.dt)
        psi = st.arm.fit(self._rows[r] for r in records)
        if psi is None:
            return None
        env = self._fit(np.vstack([r.x for r in records]), np.vstack([r.f for r in records]))
        return Fitted(env, psi)

    def costs(self, thetas, fitted: Fitted) -> np.ndarray:
        """Predicted V (3.9) of each row of ``thetas`` (non-finite where the run leaves the workspace)."""
        tr = self._trial
        m = tr.setup.n_theta
        thetas = np.asarray(thetas, float)
        if thetas.size == 0 or thetas.size % m or not np.isfinite(thetas).all():
            raise InputError("thetas", f"expected finite rows of {m} (theta's size), got shape {thetas.shape}")
        env = self._no_force if fitted.environment is None else fitted.environment.parameters()
        P = np.array([tr.parameters(th, env, fitted.psi) for th in thetas.reshape(-1, m)])
        return tr.sim.final_states(tr.s0, tr.n_steps, P=P)[:, 11]
