"""Physics settings every robot here was tuned for; every :class:`~vlgrasp_env.sim.Sim` applies them."""

from __future__ import annotations

#: Simulation step (s). Grasp timings and step bounds assume it.
TIME_STEP = 1.0 / 240.0
#: Fewer iterations let the coupled fingers slip (about 75% success at 10); more cost time and gain nothing.
SOLVER_ITERATIONS = 50
GRAVITY = -9.81
