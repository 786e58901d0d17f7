r"""A serial arm from a URDF, written once as CasADi expressions (issue 23).

The chain from ``base`` to ``tip`` (revolute, continuous, prismatic and fixed joints) is read with the
standard library's XML parser; only ``<joint>`` origins, axes and types and ``<link>`` inertials are used
(no meshes).  As :mod:`ricl.ocp.arm` does for the 2-link arm, the Lagrangian is written per link with the
ten parameters that enter it linearly, Psi_i = [m, m c (3), I_o (xx, xy, xz, yy, yz, zz)] (c the centre of
mass and I_o the inertia about the link frame's origin, both in the link frame), so that

.. math:: M(q) = \partial^2 T / \partial\dot q^2,\quad C_{ij} = \sum_k \Gamma_{ijk}\dot q_k
          \text{ (Christoffel)},\quad G = \partial V / \partial q,\quad
          Y = \partial (M a + C b + G) / \partial \Psi

follow by differentiation (Properties 1-3: M symmetric positive definite, M' - 2C skew, M a + C b + G
= Y Psi).  The tip's position x(q) and its Jacobian J = dx/dq come from the same kinematics.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .errors import InputError

#: the joint types of a chain; ``floating`` and ``planar`` joints are refused
MOVING = ("revolute", "continuous", "prismatic")
#: the arm descriptions ricl ships (``ocp/robots/<name>.urdf``): the thesis's Table 3.1 arm and a 7-joint arm
SHIPPED = ("table_3_1", "ricl_7dof")


def shipped(name: str) -> Path:
    """The path of a URDF ricl ships (:data:`SHIPPED`)."""
    if name not in SHIPPED:
        raise InputError("arm.urdf", f"ricl ships {', '.join(SHIPPED)}; got {name!r}")
    return Path(__file__).resolve().parent / "robots" / f"{name}.urdf"


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray       # 4 x 4, parent frame -> joint frame at q = 0
    axis: np.ndarray         # unit vector in the joint frame


@dataclass(frozen=True)
class Inertial:
    """A link's mass [kg], centre of mass [m] and inertia about it [kg m^2], in the link's frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def parameters(self) -> np.ndarray:
        """Psi_i = [m, m c, I_o (xx, xy, xz, yy, yz, zz)], I_o = I_c + m (c'c 1 - c c') (parallel axes)."""
        c, m = self.com, self.mass
        Io = self.inertia + m * (c @ c * np.eye(3) - np.outer(c, c))
        return np.array([m, *(m * c), Io[0, 0], Io[0, 1], Io[0, 2], Io[1, 1], Io[1, 2], Io[2, 2]])


def _floats(text: str | None, n: int, where: str, default=None) -> np.ndarray:
    if text is None:
        if default is None:
            raise InputError(where, "missing")
        return np.asarray(default, float)
    try:
        v = np.array([float(s) for s in text.split()])
    except ValueError:
        raise InputError(where, f"expected {n} numbers, got {text!r}") from None
    if v.size != n or not np.all(np.isfinite(v)):
        raise InputError(where, f"expected {n} finite numbers, got {text!r}")
    return v


def _rpy(r, p, y) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(el, where: str) -> np.ndarray:
    T = np.eye(4)
    if el is not None:
        T[:3, :3] = _rpy(*_floats(el.get("rpy"), 3, f"{where}.rpy", [0, 0, 0]))
        T[:3, 3] = _floats(el.get("xyz"), 3, f"{where}.xyz", [0, 0, 0])
    return T


def parse(source: str | Path) -> tuple[dict[str, Inertial | None], list[Joint]]:
    """Links (name -> inertial, None for a link without one) and joints of a URDF file or text."""
    text = Path(source).read_text() if not str(source).lstrip().startswith("<") else str(source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError("arm.urdf", f"is not valid XML: {exc}") from None
    if root.tag != "robot":
        raise InputError("arm.urdf", f"the root element must be <robot>, got <{root.tag}>")
    links: dict[str, Inertial | None] = {}
    for el in root.findall("link"):
        name = el.get("name")
        inert = el.find("inertial")
        if inert is None:
            links[name] = None
            continue
        where = f"arm.urdf link {name!r} inertial"
        T = _origin(inert.find("origin"), f"{where} origin")
        mass = float(_floats((inert.find("mass") if inert.find("mass") is not None else ET.Element("m")).get("value"),
                             1, f"{where} mass")[0])
        i = inert.find("inertia")
        if i is None:
            raise InputError(f"{where} inertia", "missing")
        xx, xy, xz, yy, yz, zz = (float(_floats(i.get(k), 1, f"{where} inertia {k}")[0])
                                  for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
        Ic = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        R = T[:3, :3]
        if mass < 0 or np.linalg.eigvalsh(Ic).min() < -1e-12 * max(1.0, np.abs(Ic).max()):
            raise InputError(where, f"needs mass >= 0 and a positive semidefinite inertia; got m = {mass}")
        links[name] = Inertial(mass, T[:3, 3], R @ Ic @ R.T)
    joints = []
    for el in root.findall("joint"):
        name, kind = el.get("name"), el.get("type")
        where = f"arm.urdf joint {name!r}"
        if kind not in (*MOVING, "fixed"):
            raise InputError(where, f"type {kind!r} is not part of a serial arm (allowed: {', '.join(MOVING)}, fixed)")
        parent, child = el.find("parent"), el.find("child")
        if parent is None or child is None:
            raise InputError(where, "needs <parent link=...> and <child link=...>")
        axis = _floats(el.find("axis").get("xyz") if el.find("axis") is not None else None, 3, f"{where} axis",
                       [1, 0, 0])
        if kind in MOVING and np.linalg.norm(axis) == 0:
            raise InputError(f"{where} axis", "must be nonzero")
        joints.append(Joint(name, kind, parent.get("link"), child.get("link"), _origin(el.find("origin"),
                            f"{where} origin"), axis / max(np.linalg.norm(axis), 1e-300)))
    return links, joints


def chain(joints: list[Joint], base: str, tip: str) -> list[Joint]:
    """The joints from ``base`` to ``tip``, in order (each joint's child is the next one's parent)."""
    by_child = {j.child: j for j in joints}
    out, link = [], tip
    while link != base:
        if link not in by_child:
            raise InputError("arm.tip", f"link {tip!r} is not below {base!r} in the URDF's tree")
        out.append(by_child[link])
        link = by_child[link].parent
    return out[::-1]


def _axis_angle(axis: np.ndarray, angle) -> ca.SX:
    """Rodrigues' rotation about the unit ``axis`` by the symbolic ``angle``."""
    K = ca.DM([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return ca.DM.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * ca.mtimes(K, K)


class SerialArm:
    """The arm of a URDF between ``base`` (default: the root link) and ``tip`` (default: the last link),
    gravity ``g`` [m/s^2] in the base frame (default 9.81 along -z).

    Attributes: ``n`` joints, ``joint_names``, ``psi`` (10 per link of the chain, true values from the URDF),
    and CasADi Functions ``fk(q) -> x`` (tip position, 3), ``jacobian(q) -> J`` (3 x n),
    ``joint_model(q, qd, psi) -> (M, C, G)``, ``mass_derivative(q, qd, psi) -> M'`` (along q' by
    differentiation), ``regressor(a, b, qd, q) -> Y`` (n x 10 L) with M a + C b + G = Y psi,
    ``forward_dynamics(q, qd, tau, f, psi) -> q''`` (f a force at the tip).
    """

    def __init__(self, urdf: str | Path, base: str | None = None, tip: str | None = None,
                 g=(0.0, 0.0, -9.81)):
        links, joints = parse(urdf)
        children = {j.child for j in joints}
        roots = [name for name in links if name not in children]
        base = base or (roots[0] if len(roots) == 1 else None)
        if base is None or base not in links:
            raise InputError("arm.base", f"name the base link (the URDF has roots {roots})")
        parents = {j.parent for j in joints}
        leaves = [name for name in links if name not in parents]
        tip = tip or (leaves[0] if len(leaves) == 1 else None)
        if tip is None or tip not in links:
            raise InputError("arm.tip", f"name the tip link (the URDF has leaves {leaves})")
        path = chain(joints, base, tip)
        moving = [j for j in path if j.kind in MOVING]
        self.n, self.joint_names = len(moving), [j.name for j in moving]
        bodies = [j.child for j in path if links.get(j.child) is not None]
        self.psi = np.concatenate([links[b].parameters() for b in bodies]) if bodies else np.zeros(0)
        self._build(path, links, bodies, np.asarray(g, float))

    def _build(self, path, links, bodies, g) -> None:
        n = self.n
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        psi = ca.SX.sym("psi", 10 * len(bodies))
        R, o, k = ca.SX.eye(3), ca.SX.zeros(3), 0
        T, V, frames = 0, 0, {}
        for j in path:
            R, o = ca.mtimes(R, ca.DM(j.origin[:3, :3])), o + ca.mtimes(R, ca.DM(j.origin[:3, 3]))
            if j.kind in ("revolute", "continuous"):
                R, k = ca.mtimes(R, _axis_angle(j.axis, q[k])), k + 1
            elif j.kind == "prismatic":
                o, k = o + ca.mtimes(R, ca.DM(j.axis)) * q[k], k + 1
            frames[j.child] = (R, o)
        for b, name in enumerate(bodies):
            Rb, ob = frames[name]
            m, h, P = psi[10 * b], psi[10 * b + 1:10 * b + 4], psi[10 * b + 4:10 * b + 10]
            Io = ca.vertcat(ca.horzcat(P[0], P[1], P[2]), ca.horzcat(P[1], P[3], P[4]), ca.horzcat(P[2], P[4], P[5]))
            v = ca.jtimes(ob, q, qd)
            W = ca.mtimes(ca.reshape(ca.jtimes(ca.vec(Rb), q, qd), 3, 3), Rb.T)   # R' R^T = [omega]x
            w = ca.vertcat(W[2, 1], W[0, 2], W[1, 0])
            wb = ca.mtimes(Rb.T, w)
            T += 0.5 * m * ca.dot(v, v) + ca.dot(v, ca.cross(w, ca.mtimes(Rb, h))) + 0.5 * ca.mtimes([wb.T, Io, wb])
            V -= ca.dot(ca.DM(g), m * ob + ca.mtimes(Rb, h))
        M = ca.hessian(T, qd)[0]
        dM = [ca.jacobian(M[:, i], q) for i in range(n)]            # dM[i][r, s] = d M[r, i] / d q_s
        C = ca.SX.zeros(n, n)
        for i in range(n):
            for jj in range(n):
                C[i, jj] = sum(0.5 * (dM[jj][i, s] + dM[s][i, jj] - dM[jj][s, i]) * qd[s] for s in range(n))
        G = ca.gradient(V, q)
        x = frames[path[-1].child][1]
        J = ca.jacobian(x, q)
        a, b_ = ca.SX.sym("a", n), ca.SX.sym("b", n)
        Y = ca.jacobian(ca.mtimes(M, a) + ca.mtimes(C, b_) + G, psi)
        tau, f = ca.SX.sym("tau", n), ca.SX.sym("f", 3)
        qdd = ca.solve(M, tau + ca.mtimes(J.T, f) - ca.mtimes(C, qd) - G)
        F = ca.Function
        self.fk = F("fk", [q], [x], ["q"], ["x"])
        self.jacobian = F("J", [q], [J], ["q"], ["J"])
        self.joint_model = F("joint_model", [q, qd, psi], [M, C, G], ["q", "qd", "psi"], ["M", "C", "G"])
        self.mass_derivative = F("M_dot", [q, qd, psi], [ca.reshape(ca.jtimes(ca.vec(M), q, qd), n, n)],
                                 ["q", "qd", "psi"], ["M_dot"])
        self.regressor = F("Y", [a, b_, qd, q], [Y], ["a", "b", "qd", "q"], ["Y"])
        self.forward_dynamics = F("qdd", [q, qd, tau, f, psi], [qdd], ["q", "qd", "tau", "f", "psi"], ["qdd"])
