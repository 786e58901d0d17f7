"""mj-ch5-kobuki: the experiment of 5.6 on a plant ricl did not write.  The factory's barrier-Lyapunov
kinematic controller (``blf-kinematic``, (5.9)-(5.17)) drives a MuJoCo differential-drive base
(:class:`ricl.ocp.mujoco_plants.DifferentialDrive`: wheel-velocity servos with a torque limit, wheel-floor
friction, casters) through velocity commands at the controller's rate, as the Kobuki is driven; the same
controller class drives ricl's own model of 5.6 (:func:`ricl.ocp.plant.unicycle_kinematics`, the perfect inner
loop z = z_c the thesis assumes) through the same loop.  Both runs give a trace in ch5-kobuki's format
(state [p, eta], the signals of its loop evaluated on the measured poses, z the measured velocities), so
ch5-kobuki's claims and figures run on the MuJoCo trace unchanged; the summary and two figures give the
gap between the two plants.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ricl import controllers
from ricl.controllers import kinematic
from ricl.ocp import mujoco_plants, validate
from ricl.ocp.errors import InputError
from ricl.ocp.plant import unicycle_kinematics
from ricl.ocp.simulate import Trace
from ricl.verify import schema
from ricl.verify.parts import mobile, plant_gap
from ricl.verify.parts.velocity_loop import drive, signals_on
from ricl.verify.scenarios import ch5_kinematic
from ricl.verify.schema import Field, positive

SCHEMA = {**copy.deepcopy(ch5_kinematic.SCHEMA), "kobuki": dict(mujoco_plants.KOBUKI)}

#: what each key means (:mod:`ricl.verify.schema`)
FIELDS = {
    **ch5_kinematic.FIELDS,
    "kobuki.chassis_radius": Field("m", "MuJoCo base: chassis radius (the Kobuki's 0.176)", positive),
    "kobuki.chassis_height": Field("m", "MuJoCo base: chassis height", positive),
    "kobuki.wheel_radius": Field("m", "MuJoCo base: wheel radius (the Kobuki's 0.035)", positive),
    "kobuki.wheel_base": Field("m", "MuJoCo base: wheel separation (the Kobuki's 0.23)", positive),
    "kobuki.mass": Field("kg", "MuJoCo base: total mass (the Kobuki's 2.35)", positive),
    "kobuki.wheel_mass": Field("kg", "MuJoCo base: each wheel's mass", positive),
    "kobuki.kv": Field("N m s/rad", "MuJoCo base: wheel velocity-servo gain (torque = kv (omega_cmd - omega))",
                       positive),
    "kobuki.torque_limit": Field("N m", "MuJoCo base: each wheel motor's torque limit", positive),
    "kobuki.friction": Field("1", "MuJoCo base: wheel-floor Coulomb friction coefficient", positive),
    "kobuki.timestep": Field("s", "MuJoCo's time step (the controller's dt must be a multiple of it)", positive),
}


@dataclass
class MjCh5Run:
    """ch5-kobuki's run record (cfg, humans, trace, rho, wall_time_s) for the MuJoCo plant, and the same
    controller on ricl's model (``model``) for the comparison."""

    cfg: dict
    humans: list
    trace: Trace
    rho: dict
    wall_time_s: float
    model: Trace
    physics_s: float
    controller_s: float

    def inner_loop_error(self, tr: Trace) -> np.ndarray:
        """z - z_c per control period on the run ``tr`` (:func:`inner_loop_error`)."""
        return inner_loop_error(tr)


def controller_of(cfg, humans):
    """A fresh factory controller of the configured law (its eta starts at 0)."""
    if cfg["controller"] == "kanayama":
        k = cfg["kanayama"]
        return controllers.make("kanayama", k_x=k["k_x"], k_y=k["k_y"], k_theta=k["k_theta"])
    g = cfg["gains"]
    return controllers.make("blf-kinematic", humans=humans, L1=g["L1"], L2=g["L2"], L3=g["L3"], chi=g["chi"],
                            v_max=cfg["v_max"], omega_max=cfg["omega_max"])


def run(cfg: dict) -> MjCh5Run:
    t0 = time.perf_counter()
    cfg = schema.parse(cfg, FIELDS)
    mujoco_plants.require()
    humans = mobile.humans_of(cfg)
    _, sig, kg = ch5_kinematic.loop_functions(cfg, humans)
    dt = float(cfg["dt"])
    n = validate.steps("horizon", cfg["horizon"], dt)
    pose = np.asarray(cfg["initial_pose"], float)
    if cfg["controller"] == "blf":
        mobile.check_preconditions(cfg, humans, pose, n * dt, dt)
    if not np.isclose(dt / cfg["kobuki"]["timestep"], round(dt / cfg["kobuki"]["timestep"]), rtol=0, atol=1e-9):
        raise InputError("kobuki.timestep", f"must divide the controller's dt = {dt:g} s; got "
                                            f"{cfg['kobuki']['timestep']:g}")
    t = ca.SX.sym("t")
    p_r, z_r = mobile.configured_reference(cfg, t)
    reference = ca.Function("reference", [t], [ca.vertcat(p_r, z_r)])
    mj = mujoco_plants.DifferentialDrive(pose, dict(cfg["kobuki"]))
    tr, measured, (physics, control) = drive(mj, controller_of(cfg, humans), reference, n, dt)
    tr = signals_on(tr.require_finite(dt), sig, measured)
    model, m_measured, _ = drive(unicycle_kinematics(pose, dt), controller_of(cfg, humans), reference, n, dt)
    model = signals_on(model.require_finite(dt), sig, m_measured)
    rho = kinematic.rho_condition(kg.L1, kg.L2, kg.L3)
    return MjCh5Run(cfg, humans, tr, rho, time.perf_counter() - t0, model, physics, control)


def inner_loop_error(tr: Trace) -> np.ndarray:
    """z - z_c per control period: the velocity measured at the end of period k against the command held over
    it (0 for the perfect inner loop)."""
    return tr.signals["z"][1:] - tr.u


def gap(r: MjCh5Run) -> dict:
    """:func:`ricl.verify.parts.plant_gap.gap` of the two runs, and their largest V1."""
    return {**plant_gap.gap(r.trace, r.model, inner_loop_error(r.trace), inner_loop_error(r.model)),
            "max_V1_mujoco": float(r.trace.signals["V1"].max()), "max_V1_model": float(r.model.signals["V1"].max())}


def summary(r: MjCh5Run) -> dict:
    s = mobile.mobile_summary(r.cfg, r.trace)
    z, k = r.trace.signals["z"], np.array([r.cfg["v_max"], r.cfg["omega_max"]])
    s.update({"max_abs_v": float(np.abs(z[:, 0]).max()), "max_abs_omega": float(np.abs(z[:, 1]).max()),
              "max_velocity_ratio": float(np.max(np.abs(z) / k))})      # the actual velocities, not the commands
    horizon = float(r.trace.t[-1])
    return {**s, "rho": r.rho["rho"], "gap": gap(r), "physics_s": r.physics_s, "controller_s": r.controller_s,
            "real_time_factor": horizon / r.wall_time_s, "dt": r.cfg["dt"], "seed": r.cfg["seed"],
            "wall_time_s": r.wall_time_s}


def trace(r: MjCh5Run) -> Trace:
    return r.trace


gain_documents = ch5_kinematic.gain_documents


#: ch5-kobuki's claims, evaluated on the MuJoCo run
CLAIMS = ch5_kinematic.CLAIMS


#: the figures of this scenario's runs: "module:TABLE" of ricl.verify.figures (imported when drawn)
FIGURES = ("ch5:KINEMATIC_FIGURES", "mujoco:PLANT_FIGURES")
