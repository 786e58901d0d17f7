r"""A serial arm from a URDF, written once as CasADi expressions (issue 23).

The chain from ``base`` to ``tip`` (revolute, continuous, prismatic and fixed joints) is read with the
standard library's XML parser; only ``<joint>`` origins, axes and types and ``<link>`` inertials are used
(no meshes).  Each link carries the ten parameters that enter its dynamics linearly,
Psi_i = [m, m c (3), I_o (xx, xy, xz, yy, yz, zz)] (c the centre of mass and I_o the inertia about the link
frame's origin, both in the link frame).  One recursive Newton-Euler pass (:func:`newton_euler`) gives

.. math:: \tau(q, \dot q, a, b, \Psi) = M(q) a + C(q, \dot q) b + G(q) = Y(a, b, \dot q, q) \Psi

with C the Christoffel factorisation; M, C, G and Y follow from it by differentiation in a, b and Psi
(Properties 1-3: M symmetric positive definite, M' - 2C skew, linearity in Psi).  The tip's position x(q)
and its Jacobian J = dx/dq come from the same joint transforms.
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
#: the largest link mass [kg] and inertia entry [kg m^2] a URDF may give (the input range of every SI number)
MAX_INERTIAL = 1e12


def shipped(name: str) -> Path:
    """The path of a URDF ricl ships (:data:`SHIPPED`).

    Parameters
    ----------
    name : str
        A key of :data:`SHIPPED`.
    """
    if name not in SHIPPED:
        raise InputError("arm.urdf", f"ricl ships {', '.join(SHIPPED)}; got {name!r}")
    return Path(__file__).resolve().parent / "robots" / f"{name}.urdf"


def load(arm, base: str | None = None, tip: str | None = None, field: str = "arm") -> SerialArm:
    """A :class:`SerialArm` given one, the name of a URDF ricl ships (:data:`SHIPPED`) or a URDF file's path.

    Parameters
    ----------
    arm : SerialArm, str or Path
        An arm (returned as it is), the name of a shipped URDF or a URDF file's path.
    base, tip : str, optional
        Links that bound the chain (default: the root and the last link).
    field : str, optional
        The field name quoted in an error.
    """
    if isinstance(arm, SerialArm):
        return arm
    for key, v in (("base", base), ("tip", tip)):
        if v is not None and not isinstance(v, str):
            raise InputError(f"{field}.{key}" if field != "arm" else key, f"must be a link name or None; got {v!r}")
    path = (shipped(arm) if arm in SHIPPED else Path(arm)) if isinstance(arm, str | Path) else None
    if path is None or not path.is_file():
        raise InputError(field, f"must be a URDF file or one ricl ships ({', '.join(SHIPPED)}); got {arm!r}")
    return SerialArm(path, base=base, tip=tip)


@dataclass(frozen=True)
class Joint:
    """One joint of a URDF, as :func:`parse` reads it.

    Parameters
    ----------
    name : str
        The joint's name in the URDF.
    kind : str
        ``"revolute"``, ``"continuous"``, ``"prismatic"`` or ``"fixed"``.
    parent, child : str
        The links it joins.
    origin : (4, 4) ndarray
        Homogeneous transform from the parent's frame to the joint's [m].
    axis : (3,) ndarray
        Unit axis in the joint's frame.
    """

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray       # 4 x 4, parent frame -> joint frame at q = 0
    axis: np.ndarray         # unit vector in the joint frame


@dataclass(frozen=True)
class Inertial:
    """A link's mass [kg], centre of mass [m] and inertia about it [kg m^2], in the link's frame.

    Parameters
    ----------
    mass : float
        Mass [kg].
    com : (3,) ndarray
        Centre of mass in the link's frame [m].
    inertia : (3, 3) ndarray
        Inertia about the centre of mass [kg m^2].
    """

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
    """Links (name -> inertial, None for a link without one) and joints of a URDF file or text.

    Parameters
    ----------
    source : str or Path
        A URDF file's path or its XML text.
    """
    if str(source).lstrip().startswith("<"):
        text = str(source)
    else:
        try:
            text = Path(source).read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise InputError("arm.urdf", f"{source} is not UTF-8 text (byte {exc.start}); save it as UTF-8") from None
        except OSError as exc:
            raise InputError("arm.urdf", f"cannot read {source}: {exc.strerror or exc}") from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError("arm.urdf", f"is not valid XML: {exc}") from None
    if root.tag != "robot":
        raise InputError("arm.urdf", f"the root element must be <robot>, got <{root.tag}>")
    links: dict[str, Inertial | None] = {}
    for el in root.findall("link"):
        name = el.get("name")
        if name in links:
            raise InputError(f"arm.urdf link {name!r}", "is defined twice (link names must be unique)")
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
        moments = np.linalg.eigvalsh(Ic)
        tol = 1e-12 * max(1.0, np.abs(Ic).max())
        if not max(mass, np.abs(Ic).max()) <= MAX_INERTIAL:
            raise InputError(where, f"mass {mass:g} kg or an inertia entry of {np.abs(Ic).max():g} kg m^2: at most "
                                    f"{MAX_INERTIAL:g} (beyond, the dynamics' arithmetic overflows)")
        if not mass > 0 or moments.min() <= tol:
            raise InputError(where, f"needs mass > 0 and a positive definite inertia (a link without mass has no "
                                    f"<inertial>); got m = {mass}, principal moments {moments.tolist()}")
        a, b, c = moments
        if a + b < c - tol:   # principal moments of a physical body: each at most the sum of the other two
            raise InputError(where, f"principal moments {moments.tolist()} break the triangle inequality "
                                    f"(I1 + I2 >= I3): no physical body has them")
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
        if el.find("mimic") is not None:
            raise InputError(f"{where} mimic", f"couples it to joint {el.find('mimic').get('joint')!r}; ricl's arm "
                                               "has independent joints only (make it fixed, or remove <mimic>)")
        limit = el.find("limit")
        if limit is not None and kind in ("revolute", "prismatic") and None not in (limit.get("lower"),
                                                                                    limit.get("upper")):
            lower, upper = (float(_floats(limit.get(k), 1, f"{where} limit {k}")[0]) for k in ("lower", "upper"))
            if lower > upper:
                raise InputError(f"{where} limit", f"lower {lower:g} is above upper {upper:g}")
        joints.append(Joint(name, kind, parent.get("link"), child.get("link"), _origin(el.find("origin"),
                            f"{where} origin"), axis / max(np.linalg.norm(axis), 1e-300)))
    for j in joints:
        for end in ("parent", "child"):
            if getattr(j, end) not in links:
                raise InputError(f"arm.urdf joint {j.name!r}", f"its {end} link {getattr(j, end)!r} is not a <link> "
                                                              "of the URDF")
    _tree(joints)
    return links, joints


def _tree(joints: list[Joint]) -> None:
    """Refuse joints that are not a tree: a name twice, a joint from a link to itself, a link with two parents, a
    cycle (each refused by the joint or link at fault, before any walk along the chain could loop)."""
    names, parent_of = set(), {}
    for j in joints:
        where = f"arm.urdf joint {j.name!r}"
        if j.name in names:
            raise InputError(where, "is defined twice (joint names must be unique)")
        names.add(j.name)
        if j.parent == j.child:
            raise InputError(where, f"joins link {j.child!r} to itself")
        if j.child in parent_of:
            raise InputError(where, f"gives link {j.child!r} a second parent (joint {parent_of[j.child].name!r} is "
                                    "its first): a URDF is a tree")
        parent_of[j.child] = j
    for start in parent_of:
        seen, link = {start}, start
        while link in parent_of:
            link = parent_of[link].parent
            if link in seen:
                raise InputError(f"arm.urdf joint {parent_of[start].name!r}", f"closes a cycle through link {link!r}: "
                                 "a URDF is a tree")
            seen.add(link)


def chain(joints: list[Joint], base: str, tip: str) -> list[Joint]:
    """The joints from ``base`` to ``tip``, in order (each joint's child is the next one's parent).

    Parameters
    ----------
    joints : list of Joint
        Every joint of the URDF.
    base, tip : str
        The links at the ends of the chain.
    """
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


#: the most moving joints of a chain: the symbolic model's compile time grows about as the cube of the joints
MAX_JOINTS = 25


class SerialArm:
    """The arm of a URDF between ``base`` (default: the root link) and ``tip`` (default: the last link),
    gravity ``g`` [m/s^2] in the base frame (default 9.81 along -z).

    Attributes: ``n`` joints, ``joint_names``, ``psi`` (10 per link of the chain, true values from the URDF),
    ``reach`` ((centre, radius) [m] of a ball the tip never leaves, None with a prismatic joint),
    and CasADi Functions ``fk(q) -> x`` (tip position, 3), ``jacobian(q) -> J`` (3 x n),
    ``inverse_dynamics(q, qd, a, b, psi) -> M a + C b + G``,
    ``joint_model(q, qd, psi) -> (M, C, G)``, ``mass_derivative(q, qd, psi) -> M'`` (along q' by
    differentiation), ``regressor(a, b, qd, q) -> Y`` (n x 10 L) with M a + C b + G = Y psi,
    ``forward_dynamics(q, qd, tau, f, psi) -> q''`` (f a force at the tip).

    Parameters
    ----------
    urdf : str or Path
        A URDF file's path or its XML text.
    base, tip : str, optional
        The links that bound the chain.
    g : array_like, shape (3,), optional
        Gravity in the base frame [m/s^2].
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
        if len(moving) > MAX_JOINTS:
            raise InputError("arm", f"the chain from {base} to {tip} has {len(moving)} moving joints; at most "
                                    f"{MAX_JOINTS} (a limit on the symbolic model's size: its compile time grows "
                                    "about as the cube of the joints)")
        self.n, self.joint_names = len(moving), [j.name for j in moving]
        bodies = [j.child for j in path if links.get(j.child) is not None]
        carried = [links.get(j.child) is not None for j in path]
        for k, j in enumerate(path):   # a joint that moves no mass is a zero column of M(q): no dynamics exist
            if j.kind in MOVING and not any(carried[k:]):
                raise InputError("arm.urdf", f"no link from joint {j.name!r} to the tip {tip!r} has an <inertial>: "
                                             "the joint moves no mass, so the arm's mass matrix is singular")
        self.psi = np.concatenate([links[b].parameters() for b in bodies]) if bodies else np.zeros(0)
        self._build(path, links, bodies, np.asarray(g, float))

    def _build(self, path, links, bodies, g) -> None:
        n = self.n
        q, qd, a, b = (ca.SX.sym(s, n) for s in ("q", "qd", "a", "b"))
        psi = ca.SX.sym("psi", 10 * len(bodies))
        tau = newton_euler(path, [links.get(j.child) is not None for j in path], q, qd, a, b, psi, g)
        M, C = ca.jacobian(tau, a), ca.jacobian(tau, b)
        G = ca.substitute(tau, ca.vertcat(a, b), ca.SX.zeros(2 * n))
        R, o, k = ca.SX.eye(3), ca.SX.zeros(3), 0
        for j in path:                                       # the tip's position, in the base frame
            R, o = ca.mtimes(R, ca.DM(j.origin[:3, :3])), o + ca.mtimes(R, ca.DM(j.origin[:3, 3]))
            if j.kind in ("revolute", "continuous"):
                R, k = ca.mtimes(R, _axis_angle(j.axis, q[k])), k + 1
            elif j.kind == "prismatic":
                o, k = o + ca.mtimes(R, ca.DM(j.axis)) * q[k], k + 1
        J = ca.jacobian(o, q)
        self.reach = _reach(path)
        u, f = ca.SX.sym("tau", n), ca.SX.sym("f", 3)
        h = ca.substitute(tau, ca.vertcat(a, b), ca.vertcat(ca.SX.zeros(n), qd))     # C q' + G
        qdd = ca.solve(M, u + ca.mtimes(J.T, f) - h)
        F = ca.Function
        self.fk = F("fk", [q], [o], ["q"], ["x"])
        self.jacobian = F("J", [q], [J], ["q"], ["J"])
        self.inverse_dynamics = F("inverse_dynamics", [q, qd, a, b, psi], [tau],
                                  ["q", "qd", "a", "b", "psi"], ["tau"])
        self.joint_model = F("joint_model", [q, qd, psi], [M, C, G], ["q", "qd", "psi"], ["M", "C", "G"])
        self.mass_derivative = F("M_dot", [q, qd, psi], [ca.reshape(ca.jtimes(ca.vec(M), q, qd), n, n)],
                                 ["q", "qd", "psi"], ["M_dot"])
        self.regressor = F("Y", [a, b, qd, q], [ca.jacobian(tau, psi)], ["a", "b", "qd", "q"], ["Y"])
        self.joint_regressor = self.regressor          # the name ocp/arm.py's 2-link arm gives it
        self.forward_dynamics = F("qdd", [q, qd, u, f, psi], [qdd], ["q", "qd", "tau", "f", "psi"], ["qdd"])


def _reach(path) -> tuple[np.ndarray, float] | None:
    """(centre, radius) of a ball the tip never leaves, in the base frame: the first moving joint's origin (fixed
    by the fixed joints before it) and the sum of the link offsets after it, plus the tip's; None where a prismatic
    joint makes the reach depend on its travel."""
    if any(j.kind == "prismatic" for j in path):
        return None
    R, o, first = np.eye(3), np.zeros(3), None
    radius = 0.0
    for j in path:
        if first is None:
            o, R = o + R @ j.origin[:3, 3], R @ j.origin[:3, :3]
            if j.kind in MOVING:
                first = o.copy()
        else:
            radius += float(np.linalg.norm(j.origin[:3, 3]))
    return (first if first is not None else o), radius


def _cross(v, w):
    """Spatial motion cross product v x w, v = [omega; v_o] (angular first, Featherstone's order)."""
    return ca.vertcat(ca.cross(v[:3], w[:3]), ca.cross(v[:3], w[3:]) + ca.cross(v[3:], w[:3]))


def _cross_force(v, f):
    """Spatial force cross product v x* f, f = [n; f]."""
    return ca.vertcat(ca.cross(v[:3], f[:3]) + ca.cross(v[3:], f[3:]), ca.cross(v[:3], f[3:]))


def _inertia_times(p, w):
    """I w for the body inertia of the parameters p = [m, m c, I_o] (10) about the link frame's origin."""
    m, h, P = p[0], p[1:4], p[4:10]
    Io = ca.vertcat(ca.horzcat(P[0], P[1], P[2]), ca.horzcat(P[1], P[3], P[4]), ca.horzcat(P[2], P[4], P[5]))
    return ca.vertcat(ca.mtimes(Io, w[:3]) + ca.cross(h, w[3:]), m * w[3:] - ca.cross(h, w[:3]))


def newton_euler(path, has_body, q, qd, a, b, psi, g) -> ca.SX:
    r"""tau = M(q) a + C(q, q') b + G(q) by a recursive Newton-Euler pass in link coordinates.

    Outward, with X the motion transform from a link's parent to it and S its joint's axis (6):
    v_i = X v_p + S q'_k, w_i = X w_p + S b_k, alpha_i = X alpha_p + S a_k + v_i x S b_k (alpha_0 = -g),
    so that w_i = J_i b and alpha_i = J_i a + J'_i b - X_i g.  Each body's force is
    f_i = I_i alpha_i + B_i(v_i) w_i with B(v) w = (v x* I w + w x* I v - I (v x w)) / 2, the body-level
    factorisation whose sum C = sum_i J_i' (I_i J'_i + B_i J_i) is the Christoffel C of the Lagrangian
    (Echeandia and Wensing 2021); then B v = v x* I v gives C q' the Coriolis and centrifugal torques,
    and M' - 2C is skew (Property 2).  Inward: tau_k = S' f_i and the parent receives X' f_i.
    tau is linear in psi (10 per body, Property 3).

    Parameters
    ----------
    path : list of Joint
        The chain's joints, base to tip (:func:`chain`).
    has_body : list of bool
        Whether each joint's child link carries inertia.
    q, qd : casadi.SX, shape (n,)
        Joint positions [rad or m] and velocities [rad/s or m/s].
    a, b : casadi.SX, shape (n,)
        The vectors multiplied by M and by C.
    psi : casadi.SX, shape (10 n,)
        Inertial parameters, 10 per link [kg, kg m, kg m^2].
    g : casadi.SX or array_like, shape (3,)
        Gravity in the base frame [m/s^2].
    """
    zero = ca.SX.zeros(6)
    v, w, alpha = zero, zero, ca.vertcat(ca.SX.zeros(3), -ca.DM(g))
    frames, k, body = [], 0, 0
    for j, inertial in zip(path, has_body, strict=True):
        R, p, S = ca.DM(j.origin[:3, :3]), ca.DM(j.origin[:3, 3]), None
        if j.kind in ("revolute", "continuous"):
            R, S = ca.mtimes(R, _axis_angle(j.axis, q[k])), ca.vertcat(ca.DM(j.axis), ca.DM.zeros(3))
        elif j.kind == "prismatic":
            p, S = p + ca.mtimes(R, ca.DM(j.axis)) * q[k], ca.vertcat(ca.DM.zeros(3), ca.DM(j.axis))

        def X(m, R=R, p=p):                              # parent's motion vector -> this link's frame
            return ca.vertcat(ca.mtimes(R.T, m[:3]), ca.mtimes(R.T, m[3:] + ca.cross(m[:3], p)))

        v, w, alpha = X(v), X(w), X(alpha)
        if S is not None:
            v, w = v + S * qd[k], w + S * b[k]
            alpha = alpha + S * a[k] + _cross(v, S) * b[k]
        f = zero
        if inertial:
            P = psi[10 * body:10 * body + 10]
            Iv, Iw = _inertia_times(P, v), _inertia_times(P, w)
            f = (_inertia_times(P, alpha)
                 + 0.5 * (_cross_force(v, Iw) + _cross_force(w, Iv) - _inertia_times(P, _cross(v, w))))
            body += 1
        frames.append((R, p, S, k, f))
        k += S is not None
    tau, f_child = [None] * q.numel(), zero
    for R, p, S, k, f in reversed(frames):
        f = f + f_child
        if S is not None:
            tau[k] = ca.dot(S, f)
        n_, f_ = ca.mtimes(R, f[:3]), ca.mtimes(R, f[3:])
        f_child = ca.vertcat(n_ + ca.cross(p, f_), f_)       # this link's force in its parent's frame
    return ca.vertcat(*tau) if tau else ca.SX.zeros(0)
