r"""Plants that ricl did not derive: MuJoCo models (the optional ``mujoco`` package, ``pip install
'ricl[mujoco]'``) behind the :class:`ricl.ocp.plant.Plant` interface.

:class:`DifferentialDrive` is a Kobuki-like base (5.6): a cylindrical chassis on two driven wheels and two
frictionless casters, on a floor with Coulomb friction; each wheel has a velocity servo (torque
kv (omega_cmd - omega), clipped to the motor's torque limit), so the velocity command z_c = [v, omega]
is followed with lag, saturation and possibly slip, not exactly as the thesis assumes.  The numbers
(:data:`KOBUKI`) are the Kobuki's published size and mass; the servo gain and torque limit are ricl's
choice from physical sense (docs/deviations.md).  Sensors: the chassis pose (``framepos``, ``framequat``),
its forward and angular velocity (``velocimeter``, ``gyro`` in the chassis frame) and the wheel speeds.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from . import validate
from .errors import InputError

#: a caster's contact: frictionless (its own condim and priority over the floor's) and soft (a 50 ms spring), so
#: that the casters level the chassis while the wheels carry its weight
CASTER = 'condim="1" priority="1" solref="0.05 1" mass="0.01"'
#: the Kobuki's chassis radius [m], height [m], wheel radius [m], wheel separation [m], mass [kg] (its
#: published specification), each wheel's mass [kg]; wheel-servo gain kv [N m s/rad] (time constant
#: ~ m r^2 / (2 kv) = 20 ms) and torque limit [N m]; floor friction; MuJoCo's time step [s]
KOBUKI = {"chassis_radius": 0.176, "chassis_height": 0.09, "wheel_radius": 0.035, "wheel_base": 0.23,
          "mass": 2.35, "wheel_mass": 0.1, "kv": 0.075, "torque_limit": 0.5, "friction": 0.8, "timestep": 5e-4}


def available() -> bool:
    """Whether the ``mujoco`` package is installed."""
    return importlib.util.find_spec("mujoco") is not None


def require() -> None:
    """Refuse, in one line naming the extra, when MuJoCo is not installed."""
    if not available():
        raise InputError("mujoco", "this scenario runs on MuJoCo: install it with pip install 'ricl[mujoco]'")


def kobuki_xml(params: dict, pose0) -> str:
    """The MJCF text of the differential-drive base at ``pose0`` = [x, y, theta] (floor at z = 0)."""
    unknown = sorted(set(params) - set(KOBUKI))
    if unknown:
        raise InputError(f"kobuki.{unknown[0]}", f"unknown parameter; allowed: {', '.join(KOBUKI)}")
    p = {**KOBUKI, **params}
    for k, v in p.items():
        validate.positive(f"kobuki.{k}", v)
    R, h, r, b = p["chassis_radius"], p["chassis_height"], p["wheel_radius"], p["wheel_base"]
    if b / 2 + 0.01 > R:
        raise InputError("kobuki.wheel_base", f"the wheels ({b} m apart) must fit under the chassis (radius {R} m)")
    m_body = p["mass"] - 2 * p["wheel_mass"]
    if m_body <= 0:
        raise InputError("kobuki.mass", f"must exceed the two wheels' mass ({2 * p['wheel_mass']} kg)")
    x, y, th = validate.vector("initial_pose", pose0, 3)
    c = 0.6 * r                                           # caster radius: their bottoms on the floor
    zc = 0.01 + h / 2 - r                                 # chassis centre above the axle (1 cm ground clearance)
    # a wheel's contact is a sphere of its radius (one point under the axle, as a tyre's patch), its inertia a disc's
    wheel = ('<body name="wheel_{s}" pos="0 {y} 0"><joint name="{s}" type="hinge" axis="0 1 0"/>'
             '<geom type="sphere" size="{r}" mass="{m}"/></body>')
    return f"""<mujoco model="kobuki">
  <compiler angle="radian"/>
  <option timestep="{p['timestep']}" integrator="implicitfast"/>
  <default><geom friction="{p['friction']} 0.005 0.0001" condim="3"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1"/>
    <body name="base" pos="{x} {y} {r}" euler="0 0 {th}">
      <freejoint/>
      <geom name="chassis" type="cylinder" size="{R} {h / 2}" pos="0 0 {zc}" mass="{m_body}" contype="0"
            conaffinity="0"/>
      <site name="imu"/>
      {wheel.format(s="left", y=b / 2, r=r, m=p['wheel_mass'])}
      {wheel.format(s="right", y=-b / 2, r=r, m=p['wheel_mass'])}
      <geom type="sphere" size="{c}" pos="{R - c - 0.02} 0 {c - r}" {CASTER}/>
      <geom type="sphere" size="{c}" pos="{-(R - c - 0.02)} 0 {c - r}" {CASTER}/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="left" joint="left" kv="{p['kv']}" forcelimited="true"
              forcerange="{-p['torque_limit']} {p['torque_limit']}"/>
    <velocity name="right" joint="right" kv="{p['kv']}" forcelimited="true"
              forcerange="{-p['torque_limit']} {p['torque_limit']}"/>
  </actuator>
  <sensor>
    <framepos name="position" objtype="site" objname="imu"/>
    <framequat name="orientation" objtype="site" objname="imu"/>
    <velocimeter name="velocity" site="imu"/>
    <gyro name="rate" site="imu"/>
    <jointvel name="wheel_left" joint="left"/>
    <jointvel name="wheel_right" joint="right"/>
  </sensor>
</mujoco>"""


class DifferentialDrive:
    """The MuJoCo Kobuki-like base as a :class:`ricl.ocp.plant.Plant`: ``apply([v_c, omega_c], T)`` sets the
    wheel-speed targets (v_c -+ omega_c b/2) / r and steps MuJoCo for T; ``measure()`` gives ``pose``
    [x, y, theta] (theta continuous: unwrapped), ``z`` [v, omega] (the chassis's actual velocities),
    ``wheels`` [omega_left, omega_right] and ``slip`` (the wheels' rim speed minus the ground speed under each
    wheel, [m/s])."""

    def __init__(self, pose0, params: dict | None = None):
        require()
        import mujoco

        self._mj = mujoco
        self.params = {**KOBUKI, **(params or {})}
        self.model = mujoco.MjModel.from_xml_string(kobuki_xml(self.params, pose0))
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self._adr = {self.model.sensor(i).name: (int(self.model.sensor_adr[i]), int(self.model.sensor_dim[i]))
                     for i in range(self.model.nsensor)}
        self._theta = float(validate.vector("initial_pose", pose0, 3)[2])
        self.time = 0.0

    def _sensor(self, name: str) -> np.ndarray:
        a, d = self._adr[name]
        return self.data.sensordata[a:a + d].copy()

    def measure(self) -> dict[str, np.ndarray]:
        w, x, y, z = self._sensor("orientation")
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        self._theta += (yaw - self._theta + np.pi) % (2 * np.pi) - np.pi       # unwrapped near the last heading
        v, omega = float(self._sensor("velocity")[0]), float(self._sensor("rate")[2])
        wheels = np.concatenate([self._sensor("wheel_left"), self._sensor("wheel_right")])
        r, b = self.params["wheel_radius"], self.params["wheel_base"]
        ground = np.array([v - omega * b / 2, v + omega * b / 2])
        return {"pose": np.array([*self._sensor("position")[:2], self._theta]), "z": np.array([v, omega]),
                "wheels": wheels, "slip": wheels * r - ground}

    def apply(self, command, duration: float) -> None:
        v, omega = validate.vector("command", command, 2)
        r, b = self.params["wheel_radius"], self.params["wheel_base"]
        self.data.ctrl[:] = [(v - omega * b / 2) / r, (v + omega * b / 2) / r]
        n = validate.steps("duration", duration, self.model.opt.timestep)
        self._mj.mj_step(self.model, self.data, n)
        self.time += n * self.model.opt.timestep
