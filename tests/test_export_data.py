"""Synthetic references for the export tests (imported by the other test_export_* modules), and
checks that the synthetic data is what those tests assume.

Smooth, analytic signals so derivatives are exact: joint i follows q = a_i sin(w_i t + p_i), with
qd, qdd its exact derivatives; 2 contacts with sinusoidal wrenches; a base that translates and
yaws/pitches.
"""

from __future__ import annotations

import numpy as np

from motionopt.motion.reference import Reference

JOINTS = ("leg_left_1_joint", "leg_left_2_joint", "torso_1_joint")
CONTACTS = ("left_sole", "right_sole")


def make_reference(n: int = 41, duration: float = 2.0, joints=JOINTS, contacts=CONTACTS,
                   t0: float = 0.0, meta: dict | None = None, jitter: float = 0.0, seed: int = 7) -> Reference:
    """A Reference with `n` samples over `duration` s. `jitter` > 0 makes the grid non-uniform
    (each interior sample moved by up to jitter * step, seeded)."""
    t = t0 + np.linspace(0.0, duration, n)
    if jitter:
        rng = np.random.default_rng(seed)
        step = duration / (n - 1)
        t[1:-1] += rng.uniform(-jitter, jitter, n - 2) * step
    nj = len(joints)
    a = 0.3 + 0.2 * np.arange(nj)
    w = 2.0 + 1.3 * np.arange(nj)
    p = 0.4 * np.arange(nj)
    phase = w * t[:, None] + p
    q = a * np.sin(phase)
    qd = a * w * np.cos(phase)
    qdd = -a * w * w * np.sin(phase)
    tau = 10.0 * q + 0.5 * qdd + 3.0
    tau_friction = 0.1 * np.tanh(qd)
    yaw, pitch = 0.3 * np.sin(1.1 * t), 0.2 * np.sin(0.7 * t)
    # quaternion of Rz(yaw) Ry(pitch): (x, y, z, w)
    cy, sy, cp, sp = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    quat = np.column_stack([-sy * sp, cy * sp, sy * cp, cy * cp])
    pos = np.column_stack([0.1 * t, 0.05 * np.sin(t), 0.8 + 0.02 * np.cos(2 * t)])
    base_pose = np.column_stack([pos, quat])
    base_twist = np.column_stack([np.full_like(t, 0.1), 0.05 * np.cos(t), -0.04 * np.sin(2 * t),
                                  np.zeros_like(t), 0.14 * np.cos(0.7 * t), 0.33 * np.cos(1.1 * t)])
    base_acc = np.gradient(base_twist, t, axis=0) if n > 2 else np.zeros_like(base_twist)
    com = pos + np.array([0.0, 0.0, 0.05])
    zmp = np.column_stack([com[:, 0] + 0.02 * np.sin(3 * t), com[:, 1], np.zeros_like(t)])
    wrenches, cop = {}, {}
    for k, c in enumerate(contacts):
        s = np.sin(2.0 * t + k)
        wrenches[c] = np.column_stack([5 * s, -3 * s, 300 + 40 * s + 10 * k, 2 * s, -1.5 * s, 0.3 * s])
        cop[c] = np.column_stack([0.01 * s, 0.1 * (1 - 2 * k) + 0.0 * s, np.zeros_like(t)])
    return Reference(robot="testbot", joint_names=tuple(joints), t=t, q=q, qd=qd, qdd=qdd,
                     base_pose=base_pose, base_twist=base_twist, base_acc=base_acc, tau=tau,
                     tau_friction=tau_friction, com=com, zmp=zmp, wrenches=wrenches, cop=cop,
                     meta=meta if meta is not None else {"study_hash": "abc123", "friction": True,
                                                         "checks": {"limits": "ok", "max_torque_ratio": 0.8}})


def test_synthetic_reference_is_consistent():
    ref = make_reference()
    # qd is the exact derivative of q: finite differences agree to O(h^2)
    fd = np.gradient(ref.q, ref.t, axis=0)
    assert np.max(np.abs(fd[1:-1] - ref.qd[1:-1])) < 0.2  # h = 0.05 s, |q'''| <= 0.7 * 4.6^3
    assert np.allclose(np.linalg.norm(ref.base_pose[:, 3:], axis=1), 1.0, atol=1e-14)
    assert list(ref.wrenches) == list(CONTACTS)


def test_jittered_grid_is_strictly_increasing():
    ref = make_reference(jitter=0.3)
    assert np.all(np.diff(ref.t) > 0)
    assert np.ptp(np.diff(ref.t)) > 1e-3  # really non-uniform
