"""Spatial helpers and friction/energy formulas against Pinocchio's SE3/Motion/Force and closed forms."""

import math

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from motionopt.dynamics import friction, spatial as sp


def _random_se3(rng):
    return pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3)), rng.normal(size=3))


@pytest.mark.parametrize("seed", range(4))
def test_spatial_helpers_match_pinocchio(seed):
    rng = np.random.default_rng(seed)
    A, B = _random_se3(rng), _random_se3(rng)
    m, f, v = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    a = (A.rotation, A.translation)
    R, p = sp.se3_compose(a, (B.rotation, B.translation))
    AB = A * B
    assert np.allclose(R, AB.rotation, atol=1e-14) and np.allclose(p, AB.translation, atol=1e-14)
    R, p = sp.se3_inverse(a)
    assert np.allclose(R, A.inverse().rotation, atol=1e-14)
    assert np.allclose(p, A.inverse().translation, atol=1e-14)
    assert np.allclose(sp.act_motion(a, m), A.act(pin.Motion(m)).vector, atol=1e-14)
    assert np.allclose(sp.act_inv_motion(a, m), A.actInv(pin.Motion(m)).vector, atol=1e-14)
    assert np.allclose(sp.act_force(a, f), A.act(pin.Force(f)).vector, atol=1e-14)
    assert np.allclose(sp.act_inv_force(a, f), A.actInv(pin.Force(f)).vector, atol=1e-14)
    assert np.allclose(sp.motion_cross(v, m), pin.Motion(v).cross(pin.Motion(m)).vector, atol=1e-14)
    assert np.allclose(sp.force_cross(v, f), pin.Motion(v).cross(pin.Force(f)).vector, atol=1e-14)
    assert np.allclose(sp.skew(m[:3]) @ f[:3], np.cross(m[:3], f[:3]), atol=1e-14)


def test_quaternion_rotation_is_eigens_even_unnormalised():
    rng = np.random.default_rng(5)
    quat = rng.normal(size=4) * 1.7  # (x, y, z, w), not unit
    ref = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).matrix()  # Eigen: (w, x, y, z) ctor
    assert np.allclose(sp.quat_rotation(quat), ref, atol=1e-13)
    unit = quat / np.linalg.norm(quat)
    assert np.allclose(sp.quat_rotation(unit), pin.Quaternion(unit).matrix(), atol=1e-14)


def test_helpers_keep_the_input_kind():
    x = ca.SX.sym("x", 6)
    M = (ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3))
    out = sp.act_motion(M, x)
    assert isinstance(out, ca.SX) and out.shape == (6, 1)
    assert isinstance(sp.se3_inverse(M)[0], ca.SX)
    assert isinstance(sp.act_motion((np.eye(3), np.zeros(3)), np.ones(6)), np.ndarray)
    assert isinstance(sp.act_motion(([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0]), [1.0] * 6), list)
    # identity rotation and zero translation (Python floats) add no operation to the graph
    f = ca.Function("f", [x], [sp.act_motion(([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], [0.0] * 3), x)])
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    assert set(ops) == {ca.OP_INPUT, ca.OP_OUTPUT}  # nothing computed


# --- friction and energy (paper eqs. 4, 5) -----------------------------------------------------

U_V = np.array([0.5, 0.3, 1.2])
U_D = np.array([2.0, 1.0, 0.25])


def test_friction_closed_forms():
    assert np.all(friction.joint_friction(np.zeros(3), U_V, U_D, 10.0) == 0.0)
    # c_r qd = 1: atan(1) = pi/4, so 2 u_d/pi * pi/4 = u_d / 2
    qd = np.array([0.1, -0.1, 0.1])
    assert np.allclose(friction.joint_friction(qd, U_V, U_D, 10.0),
                       np.sign(qd) * U_D / 2 + U_V * qd, rtol=1e-15)
    # large c_r: Coulomb + viscous, within 2 u_d / (pi c_r |qd|) (atan(x) > pi/2 - 1/x)
    qd = np.array([0.3, -2.0, 5.0])
    c_r = 1e6
    coulomb = U_D * np.sign(qd) + U_V * qd
    gap = np.abs(friction.joint_friction(qd, U_V, U_D, c_r) - coulomb)
    assert np.all(gap <= 2 * U_D / (math.pi * c_r * np.abs(qd)) + 1e-15)
    assert np.all(gap > 0)


def test_friction_symbolic_equals_numeric():
    qd = ca.SX.sym("qd", 3)
    f = ca.Function("fr", [qd], [friction.joint_friction(qd, U_V, U_D, 7.0)])
    x = np.array([0.3, -1.1, 0.02])
    assert np.allclose(np.asarray(f(x)).ravel(), friction.joint_friction(x, U_V, U_D, 7.0), rtol=1e-15)


def test_joule_power_and_energy_integrand():
    R, K = np.array([0.4, 1.0, 2.0]), np.array([6.0, 8.0, 200.0])
    u, qd = np.array([12.0, -4.0, 100.0]), np.array([1.0, 2.0, -0.05])
    joule = R * u ** 2 / K ** 2
    assert np.allclose(friction.joule_power(u, R, K), joule, rtol=1e-15)
    assert np.allclose(friction.joule_power(u, R, K), [1.6, 0.25, 0.5], rtol=1e-15)
    expected = float(np.sum(joule + u * qd))  # 2.35 W + (12 - 8 - 5) W = 1.35 W
    assert friction.energy_integrand(u, qd, R, K) == pytest.approx(1.35, rel=1e-14)
    us, qs = ca.SX.sym("u", 3), ca.SX.sym("qd", 3)
    e = ca.Function("e", [us, qs], [friction.energy_integrand(us, qs, R, K)])
    assert float(e(u, qd)) == pytest.approx(expected, rel=1e-15)
    assert friction.energy_integrand(np.zeros(3), qd, R, K) == 0.0
