r"""Plants that ricl did not derive: MuJoCo models (the ``mujoco`` package, a dependency of ricl's)
behind the :class:`ricl.ocp.plant.Plant` interface.

:class:`DifferentialDrive` is a two-wheeled base: a cylindrical chassis on two driven wheels and two
frictionless casters, on a floor with Coulomb friction, among humans that are moving bodies it does not touch
(mocap cylinders).  Its wheels are driven one of two ways:

* ``actuation="velocity"`` (the Kobuki of 5.6, :data:`KOBUKI`): each wheel has a velocity servo (torque
  kv (omega_cmd - omega), clipped to the motor's torque limit), so the command z_c = [v, omega] is followed
  with lag, saturation and possibly slip, not exactly as the thesis assumes;
* ``actuation="torque"`` (the base of chapter 4, :data:`LUMIBOT`): the command is the generalised force
  tau = B_1 u = [force, moment] of the reduced model (4.9), split into the wheel torques
  u = [r/2 tau_v + r/l tau_omega, r/2 tau_v - r/l tau_omega] (right, left) and clipped to the torque limit,
  each motor's torque bounded by its torque-speed line, [-tau_s (1 + w / w_0), tau_s (1 - w / w_0)] at wheel
  speed w (stall torque tau_s, no-load speed w_0), re-evaluated at every MuJoCo step.

The sizes and masses are the Kobuki's published ones and the chapter's robot (m0, I0, l, r); servo gains,
torque limits and friction are ricl's choice from physical sense (docs/deviations.md).  Sensors: the chassis
pose (``framepos``, ``framequat``), its forward and angular velocity (``velocimeter``, ``gyro`` in the chassis
frame) and the wheel speeds.
"""

from __future__ import annotations

import math

import numpy as np

from . import validate
from .errors import InputError, MissingDependency

#: a caster's contact: frictionless (its own condim and priority over the floor's) and soft (a 50 ms spring), so
#: that the casters level the chassis while the wheels carry its weight
CASTER = 'condim="1" priority="1" solref="0.05 1" mass="0.01"'
#: the Kobuki's chassis radius [m], height [m], wheel radius [m], wheel separation [m], mass [kg] (its
#: published specification), each wheel's mass [kg]; wheel-servo gain kv [N m s/rad] (time constant
#: ~ m r^2 / (2 kv) = 20 ms) and torque limit [N m]; floor friction; MuJoCo's time step [s]
KOBUKI = {"chassis_radius": 0.176, "chassis_height": 0.09, "wheel_radius": 0.035, "wheel_base": 0.23,
          "mass": 2.35, "wheel_mass": 0.1, "kv": 0.075, "torque_limit": 0.5, "friction": 0.8, "timestep": 5e-4}
#: the chapter-4 base: the robot of 5.5 that ch4-tracking uses (m0 = 2 kg, I0 = 0.5 kg m^2 about z, wheels
#: r = 0.02 m and l = 0.09 m apart; its yaw inertia set explicitly, whatever the chassis's size), small
#: gear motors: stall torque [N m] and no-load speed [rad/s] (a current-controlled DC motor at its supply's
#: limit: the torque it can give forward falls linearly to 0 at the no-load speed, so a slipping wheel cannot
#: spin up without bound), the same floor
LUMIBOT = {"chassis_radius": 0.07, "chassis_height": 0.05, "wheel_radius": 0.02, "wheel_base": 0.09, "mass": 2.0,
           "yaw_inertia": 0.5, "wheel_mass": 0.02, "torque_limit": 0.5, "no_load_speed": 35.0, "friction": 0.8,
           "timestep": 5e-4}
ACTUATIONS = {"velocity": KOBUKI, "torque": LUMIBOT}


def available() -> bool:
    """Whether the ``mujoco`` package is installed and usable (a dependency of ricl's; absent only from an
    environment that installed ricl without its dependencies, or removed it).  It is imported to tell: after
    ``pip uninstall mujoco`` its companion distributions (mujoco-core, ...) leave a bare ``mujoco`` folder,
    which imports as an empty namespace."""
    try:
        import mujoco
    except ImportError:
        return False
    return hasattr(mujoco, "MjModel")


def require() -> None:
    """Refuse, in one line naming the command that installs it, when MuJoCo is not installed."""
    if not available():
        raise MissingDependency("mujoco", "this scenario runs on MuJoCo", "mujoco>=3.1")


def check_timestep(key: str, timestep: float, dt: float) -> None:
    """Refuse, naming ``key``, a MuJoCo time step [s] that does not divide the controller's period ``dt`` [s] into a
    whole number (at least one) of physics steps.

    Parameters
    ----------
    key : str
        The configuration key of the time step.
    timestep : float
        MuJoCo's time step [s].
    dt : float
        The controller's period [s].
    """
    ratio = float(dt) / float(timestep)
    if not (round(ratio) >= 1 and math.isclose(ratio, round(ratio), rel_tol=0, abs_tol=1e-9)):
        raise InputError(key, f"must divide the controller's dt = {dt:g} s (a whole number of MuJoCo steps per "
                              f"period); got {timestep:g}")


def base_xml(params: dict, pose0, actuation: str = "velocity", humans=()) -> str:
    """The MJCF text of the base at ``pose0`` = [x, y, theta] (floor at z = 0), with one mocap cylinder of each
    radius in ``humans`` (a zone's size, 1.7 m tall, colliding with nothing).

    Parameters
    ----------
    params : dict
        Overrides of the base's defaults (``KOBUKI`` or ``LUMIBOT`` by ``actuation``): ``chassis_radius``,
        ``chassis_height``, ``wheel_radius``, ``wheel_base`` [m], ``mass``, ``wheel_mass`` [kg],
        ``yaw_inertia`` [kg m^2], ``torque_limit`` [N m], ``kv`` [N m s/rad], ``no_load_speed`` [rad/s],
        ``friction`` (dimensionless) and ``timestep`` [s].
    pose0 : array_like, shape (3,)
        Initial pose [x [m], y [m], theta [rad]].
    actuation : {"velocity", "torque"}, optional
        Whether the wheels take velocity commands or torques.
    humans : sequence of float, optional
        Radius of each human's zone [m], one mocap cylinder each.
    """
    validate.one_of("actuation", actuation, ACTUATIONS)
    defaults = ACTUATIONS[actuation]
    unknown = sorted(set(params) - set(defaults))
    table = "kobuki" if actuation == "velocity" else "lumibot"
    if unknown:
        raise InputError(f"{table}.{unknown[0]}", f"unknown parameter; allowed: {', '.join(defaults)}")
    p = {**defaults, **params}
    for k, v in p.items():
        validate.positive(f"{table}.{k}", v)
    R, h, r, b = p["chassis_radius"], p["chassis_height"], p["wheel_radius"], p["wheel_base"]
    if b / 2 + 0.01 > R:
        raise InputError(f"{table}.wheel_base, {table}.chassis_radius",
                         f"the wheels ({b} m apart) must fit under the chassis (radius {R} m)")
    m_body = p["mass"] - 2 * p["wheel_mass"]
    if m_body <= 0:
        raise InputError(f"{table}.mass, {table}.wheel_mass",
                         f"the mass must exceed the two wheels' ({2 * p['wheel_mass']} kg)")
    x, y, th = validate.vector("initial_pose", pose0, 3)
    c = 0.6 * r                                           # caster radius: their bottoms on the floor
    zc = 0.01 + h / 2 - r                                 # chassis centre above the axle (1 cm ground clearance)
    inertial = ""
    if "yaw_inertia" in p:    # the chassis's own inertia: the total about z less the wheels' (spheres r, at b/2)
        Izz = p["yaw_inertia"] - 2 * p["wheel_mass"] * (b**2 / 4 + 0.4 * r**2)
        if Izz <= 0:
            raise InputError(f"{table}.yaw_inertia, {table}.wheel_mass, {table}.wheel_base, {table}.wheel_radius",
                             f"the yaw inertia must exceed the wheels' share ({p['yaw_inertia'] - Izz:.3g} kg m^2)")
        inertial = f'<inertial pos="0 0 {zc}" mass="{m_body}" diaginertia="{0.55 * Izz} {0.55 * Izz} {Izz}"/>'
    chassis_mass = "" if inertial else f'mass="{m_body}"'
    # a wheel's contact is a sphere of its radius (one point under the axle, as a tyre's patch)
    wheel = ('<body name="wheel_{s}" pos="0 {y} 0"><joint name="{s}" type="hinge" axis="0 1 0"/>'
             '<geom type="sphere" size="{r}" mass="{m}"/></body>')
    lim = p["torque_limit"]
    if actuation == "velocity":
        act = "".join(f'<velocity name="{s}" joint="{s}" kv="{p["kv"]}" forcelimited="true" '
                      f'forcerange="{-lim} {lim}"/>' for s in ("left", "right"))
    else:
        act = "".join(f'<motor name="{s}" joint="{s}" gear="1" ctrllimited="true" ctrlrange="{-lim} {lim}"/>'
                      for s in ("left", "right"))
    people = "".join(f'<body name="human{i}" mocap="true" pos="0 0 0.85"><geom type="cylinder" '
                     f'size="{rad} 0.85" contype="0" conaffinity="0" mass="70" rgba="0.2 0.7 0.8 0.4"/></body>'
                     for i, rad in enumerate(humans))
    return f"""<mujoco model="{table}">
  <compiler angle="radian"/>
  <option timestep="{p['timestep']}" integrator="implicitfast"/>
  <default><geom friction="{p['friction']} 0.005 0.0001" condim="3"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1"/>
    {people}
    <body name="base" pos="{x} {y} {r}" euler="0 0 {th}">
      <freejoint/>
      {inertial}
      <geom name="chassis" type="cylinder" size="{R} {h / 2}" pos="0 0 {zc}" {chassis_mass} contype="0"
            conaffinity="0"/>
      <site name="imu"/>
      {wheel.format(s="left", y=b / 2, r=r, m=p['wheel_mass'])}
      {wheel.format(s="right", y=-b / 2, r=r, m=p['wheel_mass'])}
      <geom type="sphere" size="{c}" pos="{R - c - 0.02} 0 {c - r}" {CASTER}/>
      <geom type="sphere" size="{c}" pos="{-(R - c - 0.02)} 0 {c - r}" {CASTER}/>
    </body>
  </worldbody>
  <actuator>{act}</actuator>
  <sensor>
    <framepos name="position" objtype="site" objname="imu"/>
    <framequat name="orientation" objtype="site" objname="imu"/>
    <velocimeter name="velocity" site="imu"/>
    <gyro name="rate" site="imu"/>
    <jointvel name="wheel_left" joint="left"/>
    <jointvel name="wheel_right" joint="right"/>
  </sensor>
</mujoco>"""


class _MujocoPlant:
    """What both MuJoCo plants share: the model from MJCF text, its sensors by name, the clock."""

    def _load(self, xml: str, fields: str, qpos=None) -> None:
        """The model of ``xml``; one MuJoCo refuses (e.g. a body's mass or inertia below its least, 1e-15) is
        refused by ``fields``, the parameters it was built from.  MuJoCo's warnings (an unstable simulation's "Nan,
        Inf or huge value in QPOS") are said once each as ``ricl: MuJoCo: ...`` (:func:`ricl.ocp.native.say_once`)
        rather than written to ``MUJOCO_LOG.TXT`` in the working directory, unless the process already installed
        its own handler (``mujoco.set_mju_user_warning``), which is kept."""
        require()
        import mujoco

        from .native import say_once

        if mujoco.get_mju_user_warning() is None:   # process-wide in MuJoCo: installed once, a user's kept
            mujoco.set_mju_user_warning(lambda message: say_once(f"ricl: MuJoCo: {message}"))
        self._mj = mujoco
        try:
            self.model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:
            raise InputError(fields, "MuJoCo refuses the model these parameters build: "
                                     + " ".join(str(exc).removeprefix("Error: ").split())) from None
        self.data = mujoco.MjData(self.model)
        if qpos is not None:
            self.data.qpos[:len(qpos)] = qpos
        mujoco.mj_forward(self.model, self.data)
        self._adr = {self.model.sensor(i).name: (int(self.model.sensor_adr[i]), int(self.model.sensor_dim[i]))
                     for i in range(self.model.nsensor)}
        self.time = 0.0

    def _sensor(self, name: str) -> np.ndarray:
        a, d = self._adr[name]
        return self.data.sensordata[a:a + d].copy()

    def _steps(self, duration: float) -> int:
        """Physics steps in ``duration``, checked once per distinct duration (a loop repeats the same one)."""
        if duration != getattr(self, "_last_duration", None):
            self._last_steps = validate.steps("duration", duration, self.model.opt.timestep)
            self._last_duration = duration
        return self._last_steps


class DifferentialDrive(_MujocoPlant):
    """The MuJoCo base as a :class:`ricl.ocp.plant.Plant`.  ``apply(command, T)`` steps MuJoCo for T with
    the command held: [v_c, omega_c] sets the wheel-speed targets (v_c -+ omega_c b/2) / r (velocity
    actuation), [tau_v, tau_omega] the wheel torques (torque actuation); ``move_humans(xy)`` places the humans'
    bodies.  ``measure()`` gives ``pose``
    [x, y, theta] (theta continuous: unwrapped), ``z`` [v, omega] (the chassis's actual velocities),
    ``wheels`` [omega_left, omega_right] and ``slip`` (the wheels' rim speed minus the ground speed under each
    wheel, [m/s]).

    Parameters
    ----------
    pose0 : initial pose [x, y, theta] in [m, m, rad].
    params : the base's description, overriding the actuation's defaults (``ricl scenarios mj-ch5-kobuki``
        lists the keys with their units: radii and heights in m, masses in kg, torque limits in N m).
    actuation : "velocity" (wheel-speed servos) or "torque".
    humans : radii [m] of the humans' bodies (cylinders), placed by ``move_humans``.
    """

    def __init__(self, pose0, params: dict | None = None, actuation: str = "velocity", humans=()):
        xml = base_xml(params or {}, pose0, actuation, humans)
        self.params, self.actuation = {**ACTUATIONS[actuation], **(params or {})}, actuation
        self._load(xml, "kobuki" if actuation == "velocity" else "lumibot")
        self._wheel_dofs = [int(self.model.jnt_dofadr[self.model.joint(s).id]) for s in ("left", "right")]
        self._theta = float(validate.vector("initial_pose", pose0, 3)[2])
        self._at = {k: self._adr[k][0] for k in ("orientation", "velocity", "rate", "wheel_left", "wheel_right",
                                                 "position")}

    def measure(self) -> dict[str, np.ndarray]:
        s, at = self.data.sensordata, self._at   # one read, scalar arithmetic: this runs every step
        w, x, y, z = s[at["orientation"]:at["orientation"] + 4].tolist()
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        self._theta += (yaw - self._theta + math.pi) % (2 * math.pi) - math.pi       # unwrapped near the last heading
        v, omega = float(s[at["velocity"]]), float(s[at["rate"] + 2])
        wl, wr = float(s[at["wheel_left"]]), float(s[at["wheel_right"]])
        r, b = self.params["wheel_radius"], self.params["wheel_base"]
        return {"pose": np.array([float(s[at["position"]]), float(s[at["position"] + 1]), self._theta]),
                "z": np.array([v, omega]), "wheels": np.array([wl, wr]),
                "slip": np.array([wl * r - (v - omega * b / 2), wr * r - (v + omega * b / 2)])}

    def move_humans(self, xy) -> None:
        """The humans' bodies at the positions ``xy`` (k, 2) [m]."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        self.data.mocap_pos[:len(xy), :2] = xy

    def apply(self, command, duration: float) -> None:
        a, b_ = validate.vector("command", command, 2)
        r, b = self.params["wheel_radius"], self.params["wheel_base"]
        if self.actuation == "velocity":       # [left, right] wheel-speed targets
            self.data.ctrl[:] = [(a - b_ * b / 2) / r, (a + b_ * b / 2) / r]
        else:                                  # [left, right] torques from tau = [force, moment]
            u = (r / 2 * a - r / b * b_, r / 2 * a + r / b * b_)
        n = self._steps(duration)
        if self.actuation == "velocity":
            self._mj.mj_step(self.model, self.data, n)
        else:
            ts, w0 = self.params["torque_limit"], self.params["no_load_speed"]
            qvel, ctrl = self.data.qvel, self.data.ctrl
            for _ in range(n):                 # the motors' torque-speed lines at the wheels' present speeds
                for i, dof in enumerate(self._wheel_dofs):
                    w = float(qvel[dof])
                    ctrl[i] = min(max(u[i], -ts * (1 + w / w0)), ts * (1 - w / w0))
                self._mj.mj_step(self.model, self.data)
        self.time += n * self.model.opt.timestep


#: the tip's contact sphere [m] (the plate's face sits this far beyond the wall, so that the tip's centre meets it
#: at the wall's position)
TIP = 0.005
#: the chapter-3 experiment's bench (3.5): joint motors' torque limit [N m]; the deformable surface as a plate
#: on a spring along x (stiffness from the scenario), its mass [kg] and damping ratio; the tip's force sensor
#: noise (standard deviation per axis [N], an ATI mini40's order); MuJoCo's time step [s]
BENCH = {"torque_limit": 5.0, "plate_mass": 0.05, "damping_ratio": 1.0, "force_noise": 0.02, "timestep": 5e-4}


def arm_xml(arm, wall_x: float, stiffness: float, bench: dict) -> str:
    """The MJCF text of a planar 2-link arm (:class:`ricl.ocp.arm.ArmParameters`, joints about z, the
    horizontal plane) whose tip, a small sphere on a force sensor, meets a plate at x = ``wall_x`` [m] that
    a spring of ``stiffness`` [N/m] holds (the deformable surface of 3.5).

    Parameters
    ----------
    arm : ArmParameters
        The link parameters [kg, m, kg m^2].
    wall_x : float
        Position of the plate along x [m].
    stiffness : float
        Stiffness of the spring behind the plate [N/m], > 0.
    bench : dict
        Overrides of ``BENCH``: ``torque_limit`` [N m], ``plate_mass`` [kg], ``damping_ratio`` of the plate's
        spring (dimensionless), ``force_noise`` [N] and ``timestep`` [s].
    """
    unknown = sorted(set(bench) - set(BENCH))
    if unknown:
        raise InputError(f"mujoco.{unknown[0]}", f"unknown parameter; allowed: {', '.join(BENCH)}")
    b = {**BENCH, **bench}
    for k, v in b.items():
        validate.positive(f"mujoco.{k}", v, allow_zero=k == "force_noise")
    validate.positive("wall.stiffness", stiffness)
    p = arm
    c = 2 * b["damping_ratio"] * np.sqrt(stiffness * b["plate_mass"])

    def link(name, length, m, lc, inertia, inner):
        return (f'<body name="{name}"><joint name="{name}" type="hinge" axis="0 0 1"/>'
                f'<inertial pos="{lc} 0 0" mass="{m}" diaginertia="{inertia / 2} {inertia / 2} {inertia}"/>'
                f'<geom type="capsule" fromto="0 0 0 {length} 0 0" size="0.01" contype="0" conaffinity="0"/>'
                f'<body pos="{length} 0 0">{inner}</body></body>')
    tip = (f'<body name="tip"><site name="tip"/><geom name="tip" type="sphere" size="{TIP}" mass="1e-4" '
           'solref="0.002 1"/></body>')
    chain = link("link1", p.l1, p.m1, p.lc1, p.I1, link("link2", p.l2, p.m2, p.lc2, p.I2, tip))
    return f"""<mujoco model="arm">
  <compiler angle="radian"/>
  <option timestep="{b['timestep']}" gravity="0 0 0" integrator="implicitfast"/>
  <worldbody>
    {chain}
    <body name="plate" pos="{wall_x + TIP + 0.005} 0 0">
      <joint name="surface" type="slide" axis="1 0 0" stiffness="{stiffness}" damping="{c}"/>
      <geom name="plate" type="box" size="0.005 0.3 0.05" mass="{b['plate_mass']}" solref="0.002 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="link1" ctrllimited="true" ctrlrange="{-b['torque_limit']} {b['torque_limit']}"/>
    <motor name="elbow" joint="link2" ctrllimited="true" ctrlrange="{-b['torque_limit']} {b['torque_limit']}"/>
  </actuator>
  <sensor>
    <jointpos name="q1" joint="link1"/><jointpos name="q2" joint="link2"/>
    <jointvel name="qd1" joint="link1"/><jointvel name="qd2" joint="link2"/>
    <force name="force" site="tip"/>
    <framepos name="tip" objtype="site" objname="tip"/>
    <framequat name="tip_frame" objtype="site" objname="tip"/>
  </sensor>
</mujoco>"""


class PlanarArm(_MujocoPlant):
    """The MuJoCo bench as a :class:`ricl.ocp.plant.Plant`: ``apply(tau, T)`` holds the joint torques (clipped
    to the motors' limit) for T; ``measure()`` gives ``q``, ``qd``, ``f`` (the surface's force on the tip, in
    the base frame, with the sensor's Gaussian noise from ``seed``), ``x`` (the tip's position, base frame)
    and ``f_true`` (without the noise).

    Parameters
    ----------
    arm : the arm's parameter set (:class:`ricl.ocp.arm.ArmParameters`: masses in kg, lengths in m).
    q0 : initial joint angles [rad] (2,).
    wall_x : the plate's rest position along x [m], base frame.
    stiffness : the plate's spring [N/m].
    bench : the bench's options over BENCH (torque_limit [N m], plate_mass [kg], damping_ratio [1],
        force_noise [N], timestep [s]).
    seed : seed of the force sensor's noise [-].
    """

    def __init__(self, arm, q0, wall_x: float, stiffness: float, bench: dict | None = None, seed: int = 0):
        self.bench = {**BENCH, **(bench or {})}
        self._load(arm_xml(arm, wall_x, stiffness, bench or {}), "arm, mujoco", validate.vector("q0", q0, 2))
        self._rng = np.random.default_rng(seed)
        self._noise, self._next = np.zeros((0, 2)), 0   # the sensor noise, drawn in blocks (the same sequence)
        at = {k: self._adr[k][0] for k in ("q1", "q2", "qd1", "qd2", "force", "tip", "tip_frame")}
        self._q = [at["q1"], at["q2"]]
        self._qd = [at["qd1"], at["qd2"]]
        self._f, self._x = slice(at["force"], at["force"] + 2), slice(at["tip"], at["tip"] + 2)
        self._frame = at["tip_frame"]

    def _force_noise(self) -> np.ndarray:
        if self._next == len(self._noise):
            self._noise, self._next = self._rng.normal(0.0, self.bench["force_noise"], (4096, 2)), 0
        self._next += 1
        return self._noise[self._next - 1]

    def noise_ahead(self, count: int) -> np.ndarray:
        """The sensor's next ``count`` noise draws (count, 2), those ``count`` measurements would add, not yet taken
        (:meth:`noise_taken` takes them): for a loop that measures natively (:mod:`ricl.ocp.mujoco_loop`)."""
        while len(self._noise) - self._next < count:   # more blocks, drawn as measure() would draw them
            more = self._rng.normal(0.0, self.bench["force_noise"], (4096, 2))
            self._noise, self._next = np.vstack([self._noise[self._next:], more]), 0
        return np.ascontiguousarray(self._noise[self._next:self._next + count])

    def noise_taken(self, count: int) -> None:
        """``count`` draws of :meth:`noise_ahead` taken by measurements."""
        self._next += count

    def measure(self) -> dict[str, np.ndarray]:
        s = self.data.sensordata.tolist()      # one read, scalar arithmetic: this runs every step
        w, x, y, z = s[self._frame:self._frame + 4]
        fx, fy = s[self._f]
        # f = -R f_sensor with R the tip frame's rotation (its upper 2 x 2): the sensor reads the tip's pull on
        # its parent
        f = np.array([-((1 - 2 * (y * y + z * z)) * fx + 2 * (x * y - w * z) * fy),
                      -(2 * (x * y + w * z) * fx + (1 - 2 * (x * x + z * z)) * fy)])
        noisy = f + self._force_noise() if self.bench["force_noise"] else f
        (q1, q2), (qd1, qd2) = self._q, self._qd
        return {"q": np.array((s[q1], s[q2])), "qd": np.array((s[qd1], s[qd2])), "f": noisy, "f_true": f,
                "x": np.array(s[self._x])}

    def apply(self, command, duration: float) -> None:
        self.data.ctrl[:] = validate.vector("command", command, 2)
        n = self._steps(duration)
        self._mj.mj_step(self.model, self.data, n)
        self.time += n * self.model.opt.timestep
