"""A serial arm from a URDF (ocp/urdf.py), against ricl's own 2-link model and an engine ricl did not write.

The Table 3.1 URDF must reproduce ocp/arm.py's M, C, G, J and x to 1e-12; the 7-joint arm's M and bias
C q' + G must agree with MuJoCo's (``mj_fullM``, ``qfrc_bias``, its own URDF importer) to 1e-10 relative,
at random states; Properties 1-3 must hold on it."""

import casadi as ca
import numpy as np
import pytest

from ricl.ocp.arm import TABLE_3_1, TwoLinkArm
from ricl.ocp.errors import InputError
from ricl.ocp.urdf import SerialArm, shipped

STATES = [np.random.default_rng(k).uniform(-2.5, 2.5, 14) for k in range(10)]


@pytest.fixture(scope="module")
def seven():
    return SerialArm(shipped("ricl_7dof"))


@pytest.fixture(scope="module")
def mujoco_seven():
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_path(str(shipped("ricl_7dof")))
    return mujoco, m, mujoco.MjData(m)


@pytest.mark.parametrize("k", range(len(STATES)))
def test_the_table_3_1_urdf_reproduces_ricls_2_link_model(k):
    ua, arm = SerialArm(shipped("table_3_1"), g=(0.0, 0.0, 0.0)), TwoLinkArm(TABLE_3_1)
    q, qd = STATES[k][:2], STATES[k][2:4]
    for mine, theirs in zip(ua.joint_model(q, qd, ua.psi), arm.joint_model(q, qd, arm.psi), strict=True):
        assert np.abs(np.array(mine) - np.array(theirs)).max() < 1e-12
    assert np.abs(np.array(ua.jacobian(q))[:2] - np.array(arm.jacobian(q))).max() < 1e-12
    assert np.abs(np.array(ua.fk(q)).ravel()[:2] - np.array(arm.fk(q)).ravel()).max() < 1e-12


@pytest.mark.parametrize("k", range(len(STATES)))
def test_the_7_joint_arm_agrees_with_mujoco(seven, mujoco_seven, k):
    mujoco, m, d = mujoco_seven
    q, qd = STATES[k][:7], STATES[k][7:]
    d.qpos[:], d.qvel[:] = q, qd
    d.qfrc_applied[:] = tau = np.linspace(-5.0, 5.0, 7)
    mujoco.mj_forward(m, d)
    M_mj = np.zeros((7, 7))
    mujoco.mj_fullM(m, d, M_mj)
    M, C, G = (np.array(v) for v in seven.joint_model(q, qd, seven.psi))
    bias = C @ qd + G.ravel()
    assert np.abs(M - M_mj).max() < 1e-10 * np.abs(M_mj).max()
    assert np.abs(bias - d.qfrc_bias).max() < 1e-10 * np.abs(d.qfrc_bias).max()
    qdd = np.array(seven.forward_dynamics(q, qd, tau, np.zeros(3), seven.psi)).ravel()
    assert np.abs(qdd - d.qacc).max() < 1e-9 * np.abs(d.qacc).max()


@pytest.mark.parametrize("k", range(len(STATES)))
def test_properties_1_to_3_on_the_7_joint_arm(seven, k):
    q, qd = STATES[k][:7], STATES[k][7:]
    a, b = np.cos(STATES[k][:7]), np.sin(STATES[k][7:])
    M, C, G = (np.array(v) for v in seven.joint_model(q, qd, seven.psi))
    assert np.abs(M - M.T).max() < 1e-14 * np.abs(M).max() and np.linalg.eigvalsh(M).min() > 0     # Property 1
    S = np.array(seven.mass_derivative(q, qd, seven.psi)) - 2 * C
    assert np.abs(S + S.T).max() < 1e-12 * max(np.abs(C).max(), 1.0)                               # Property 2
    Y = np.array(seven.regressor(a, b, qd, q))
    assert Y.shape == (7, seven.psi.size)
    assert np.abs(Y @ seven.psi - (M @ a + C @ b + G.ravel())).max() < 1e-12 * np.abs(M @ a).max()  # Property 3


@pytest.mark.parametrize("k", range(3))
def test_the_7_joint_arms_C_is_the_christoffel_one(seven, k):
    """C_ij = sum_s (dM_ij/dq_s + dM_is/dq_j - dM_js/dq_i) q'_s / 2, from M's own derivatives."""
    q_, qd = ca.SX.sym("q", 7), STATES[k][7:]
    dM = ca.Function("dM", [q_], [ca.jacobian(ca.vec(seven.joint_model(q_, qd, seven.psi)[0]), q_)])
    D = np.array(dM(STATES[k][:7])).reshape(7, 7, 7, order="F")        # D[i, j, s] = d M_ij / d q_s
    christoffel = 0.5 * np.einsum("ijs,s->ij", D + D.transpose(0, 2, 1) - D.transpose(2, 1, 0), qd)
    C = np.array(seven.joint_model(STATES[k][:7], qd, seven.psi)[1])
    assert np.abs(C - christoffel).max() < 1e-12 * np.abs(C).max()


@pytest.mark.parametrize("text, field", [
    ("<robot", "arm.urdf"),
    ("<arm/>", "arm.urdf"),
    ('<robot><link name="a"/><link name="b"/><joint name="j" type="floating"><parent link="a"/>'
     '<child link="b"/></joint></robot>', "joint 'j'"),
    ('<robot><link name="a"/><link name="b"><inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" '
     'iyy="1" iyz="0" izz="1"/></inertial></link><joint name="j" type="revolute"><parent link="a"/>'
     '<child link="b"/></joint></robot>', "link 'b' inertial"),
    ('<robot><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>'
     '<child link="b"/><axis xyz="0 0 x"/></joint></robot>', "axis"),
])
def test_a_bad_urdf_is_refused_by_name(text, field):
    with pytest.raises(InputError, match=field):
        SerialArm(text)


def test_a_tip_off_the_chain_is_refused():
    with pytest.raises(InputError, match="arm.tip"):
        SerialArm(shipped("ricl_7dof"), tip="nowhere")


def _urdf(links: str, joints: str) -> str:
    return f'<robot name="r">{links}{joints}</robot>'


_INERTIAL = ('<inertial><mass value="{m}"/><inertia ixx="{a}" iyy="{b}" izz="{c}" ixy="0" ixz="0" iyz="0"/>'
             '</inertial>')


def _link(name, m=1.0, a=0.1, b=0.1, c=0.1):
    return f'<link name="{name}">{_INERTIAL.format(m=m, a=a, b=b, c=c)}</link>'


def _joint(name, parent, child):
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            '<axis xyz="0 0 1"/></joint>')


@pytest.mark.parametrize("text, field, words", [
    (_urdf(_link("a") + _link("b"), _joint("j1", "a", "b") + _joint("j2", "b", "a")), "arm.urdf joint", "cycle"),
    (_urdf(_link("a"), _joint("j1", "a", "a")), "arm.urdf joint 'j1'", "itself"),
    (_urdf(_link("a") + _link("a"), ""), "arm.urdf link 'a'", "defined twice"),
    (_urdf(_link("a") + _link("b") + _link("c"), _joint("j1", "a", "c") + _joint("j2", "b", "c")),
     "arm.urdf joint 'j2'", "second parent"),
    (_urdf(_link("a") + _link("b"), _joint("j1", "a", "b") + _joint("j1", "a", "b")), "arm.urdf joint 'j1'",
     "defined twice"),
    (_urdf(_link("a", m=0.0), ""), "arm.urdf link 'a' inertial", "mass > 0"),
    (_urdf(_link("a", a=0.1, b=0.1, c=0.5), ""), "arm.urdf link 'a' inertial", "triangle inequality"),
    (_urdf(_link("a", m=1e300), ""), "arm.urdf link 'a' inertial", "at most 1e\\+12"),
    (_urdf(_link("a"), _joint("j1", "a", "ghost")), "arm.urdf joint 'j1'", "'ghost' is not a <link>"),
    (_urdf(_link("a") + _link("b"), _joint("j1", "a", "b").replace("</joint>", '<mimic joint="j0"/></joint>')),
     "arm.urdf joint 'j1' mimic", "independent joints only"),
    (_urdf(_link("a") + _link("b"), _joint("j1", "a", "b").replace(
        "</joint>", '<limit lower="3" upper="-3" effort="1" velocity="1"/></joint>')), "arm.urdf joint 'j1' limit",
     "above upper"),
])
def test_a_urdf_that_is_not_a_physical_tree_is_refused_at_once(text, field, words):
    """Cycles, self-loops, duplicate names, a link with two parents, a joint to a link that does not exist, a
    massless, unphysical or absurdly heavy inertial, a mimic joint (not modelled: the arm would be another robot),
    inverted limits: refused by the element at fault, before any walk along the chain (a cycle looped forever with
    growing memory)."""
    from ricl.ocp.urdf import parse

    with pytest.raises(InputError, match=words) as e:
        parse(text)
    assert e.value.field.startswith(field), e.value.field


def test_a_urdf_file_that_is_not_utf8_is_refused_by_name(tmp_path):
    from ricl.ocp.urdf import parse

    path = tmp_path / "bad.urdf"
    path.write_bytes(b"\xff\xfe<robot/>")
    with pytest.raises(InputError, match="not UTF-8") as e:
        parse(path)
    assert e.value.field == "arm.urdf"


def test_a_chain_whose_joint_moves_no_mass_is_refused(tmp_path):
    """Links without <inertial> are massless (a URDF's frames); a moving joint with none below it is a zero
    column of M(q), which no law can invert: refused when the arm is built, by arm.urdf."""
    from ricl.ocp.urdf import SerialArm

    text = _urdf('<link name="a"/><link name="b"/>' + _link("c"),
                 _joint("j1", "a", "b") + _joint("j2", "b", "c").replace('"0 0 1"', '"0 1 0"'))
    SerialArm(text)   # c's mass is below both joints
    with pytest.raises(InputError, match="moves no mass") as e:
        SerialArm(text.replace(_link("c"), '<link name="c"/>'))
    assert e.value.field == "arm.urdf"
