"""Physics settings every robot here was tuned for; the env calls :func:`configure_physics` once."""

from __future__ import annotations

import pybullet as p

#: Simulation step (s). Grasp timings and step bounds assume it.
TIME_STEP = 1.0 / 240.0
#: Fewer iterations let the coupled fingers slip (about 75% success at 10); more cost time and gain nothing.
SOLVER_ITERATIONS = 50
GRAVITY = -9.81


def configure_physics(client: int) -> None:
    """Set gravity, the time step and solver iterations the grasp primitives rely on."""
    p.setGravity(0.0, 0.0, GRAVITY, physicsClientId=client)
    p.setPhysicsEngineParameter(
        fixedTimeStep=TIME_STEP, numSolverIterations=SOLVER_ITERATIONS, physicsClientId=client
    )
