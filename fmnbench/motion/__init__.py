"""Layer 8, robots in motion.

Owns the one ``Scenario`` (``scenario``: goals, obstacles, arena and the potential phi), the
dynamics (``simulation``: ``MotionParams``, ``Simulation``), a recorded run and its saved
arrays (``recording``, ``report``), link statistics (``linkstats``: survival, churn,
Kaplan-Meier lifetimes) and the families' link dynamics in motion (``link_dynamics``).
The radio-range network (``connectivity``: UDG(R), its weighted Laplacian, lambda_2) and
connectivity-keeping navigation (``keep_connected``: tether, ji-egerstedt, lambda2) live here
too; trajectory input gets a module here.

May import: every layer below, and the public API ``fmnbench``.
"""

from .scenario import Scenario, load_scenario, scenario_robots
from .simulation import MotionParams, Simulation, StepResult, load_motion_config

__all__ = ["MotionParams", "Scenario", "Simulation", "StepResult", "load_motion_config",
           "load_scenario", "scenario_robots"]
