"""CLIPORT-Grasp, the paper's pixel-wise baseline: a top-down action grid and the network that scores it.

:class:`TopDownGraspGrid` is the env's proposer for this baseline (every cell x rotation of the top view is
a grasp); :class:`CLIPortFusion` is the ``fusion_class`` that gives one feature per grid action to the
discrete SAC policy's heads. ``vlgrasp train --config cliport-grasp`` trains it.
"""

from vlgrasp_agents.cliport.fusion import CLIPortFusion
from vlgrasp_agents.cliport.grid import TopDownGraspGrid

__all__ = ["CLIPortFusion", "TopDownGraspGrid"]
