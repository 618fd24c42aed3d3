"""The 2-DOF bounce-pitch oracle, shared by the modal tests (test_modes, test_pressure)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sims.simulation import Simulation


def chassis_geometry(sim: Simulation) -> tuple[float, float, float, float]:
    """From the compiled model: mass (kg), pitch inertia of the whole vehicle about its COM
    (kg m^2), COM to front and rear axle a, b (m)."""
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    idx = sim.indices[0]
    bodies = [b for b in range(m.nbody) if m.body_rootid[b] == idx.chassis_body]
    mass = float(sum(m.body_mass[b] for b in bodies))
    com = sum(m.body_mass[b] * d.xipos[b] for b in bodies) / mass
    inertia = np.zeros((3, 3))
    for b in bodies:
        rot = d.ximat[b].reshape(3, 3)
        r = d.xipos[b] - com
        inertia += rot @ np.diag(m.body_inertia[b]) @ rot.T
        inertia += m.body_mass[b] * (r @ r * np.eye(3) - np.outer(r, r))
    iyy = float(inertia[1, 1])
    a = float(d.xpos[idx.body_ids[:2], 0].mean() - com[0])  # COM to front axle
    b = float(com[0] - d.xpos[idx.body_ids[2:], 0].mean())  # COM to rear axle
    return mass, iyy, a, b


def frequencies(
    mass: float, iyy: float, a: float, b: float, kf: float, kr: float
) -> tuple[float, float]:
    """The two undamped frequencies (Hz, lower first) for axle tyre rates kf, kr (N/m)."""
    stiffness = np.array([[kf + kr, kf * a - kr * b], [kf * a - kr * b, kf * a**2 + kr * b**2]])
    omega2 = np.linalg.eigvals(np.linalg.solve(np.diag([mass, iyy]), stiffness)).real
    f1, f2 = np.sort(np.sqrt(omega2)) / (2.0 * math.pi)
    return float(f1), float(f2)
