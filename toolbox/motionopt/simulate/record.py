"""The simulated motion as a `motionopt.motion.reference.Reference` (`simulated.npz` in the point folder).

Same format as reference.npz so the dashboards and exports read it unchanged: the plant's joints,
base pose / twist / acceleration, the motor torque it applied in `tau` and its joint friction in
`tau_friction`, the centre of mass, and per contact the wrench and CoP from the plant's contact
forces, with the ZMP of their sum. meta["source"] = "simulation".
"""

from __future__ import annotations

import numpy as np


def simulated_reference(trace, robot, *, every: int = 1, meta: dict | None = None):
    """A Reference of every `every`-th control instant of a trace (CoP and ZMP as in
    numeric.center_of_pressure / numeric.zero_moment_point, for all samples at once)."""
    from ..motion.reference import Reference
    from .rigid import cross

    samples = trace.samples[::max(1, int(every))]
    n = len(samples)
    stack = lambda name: np.array([getattr(s, name) for s in samples])  # noqa: E731
    wrenches = {c: np.array([s.wrenches[c] for s in samples]) for c in robot.contacts}
    cop = {}
    F, M = np.zeros((n, 3)), np.zeros((n, 3))
    height = np.full(n, np.inf)
    for c, contact in robot.contacts.items():
        w = wrenches[c]
        T = np.array([s.sole_poses[c] for s in samples])
        R, o = T[:, :3, :3], T[:, :3, 3]
        z = contact.sole.z_surf
        loaded = w[:, 2] > 1e-9
        fz = np.where(loaded, w[:, 2], 1.0)
        local = np.column_stack([-(w[:, 4] + z * w[:, 0]) / fz, (w[:, 3] - z * w[:, 1]) / fz,
                                 np.full(n, -z)])
        cop[c] = np.where(loaded[:, None], np.einsum("kij,kj->ki", R, local) + o, np.nan)
        f = np.einsum("kij,kj->ki", R, w[:, :3])
        m = np.einsum("kij,kj->ki", R, w[:, 3:]) + cross(o, f)
        F += np.where(loaded[:, None], f, 0.0)
        M += np.where(loaded[:, None], m, 0.0)
        height = np.where(loaded, np.minimum(height, o[:, 2] - z * R[:, 2, 2]), height)
    zmp = np.full((n, 3), np.nan)
    ok = (F[:, 2] > 1e-9) & np.isfinite(height)
    h = height[ok]
    zmp[ok] = np.column_stack([(h * F[ok, 0] - M[ok, 1]) / F[ok, 2], (M[ok, 0] + h * F[ok, 1]) / F[ok, 2], h])
    return Reference(
        robot=robot.name, joint_names=tuple(robot.joint_names), t=stack("t"), q=stack("q"),
        qd=stack("qd"), qdd=stack("qdd"), base_pose=stack("base_pose"), base_twist=stack("base_twist"),
        base_acc=stack("base_acc"), tau=stack("u"), tau_friction=stack("friction"), com=stack("com"),
        zmp=zmp, wrenches=wrenches, cop=cop, meta={"source": "simulation", **(meta or {})})
