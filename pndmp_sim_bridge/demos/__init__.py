"""End-to-end simulated demos on the Panda (no ROS).

- :func:`grasp_demo` (:mod:`.grasp`): the overhead camera finds the bottle; PNDMP plans the
  approach and the transfer from expert demonstrations; every failed kinematic rollout becomes a
  negative built from its contacts (method 7.4) and the model is refitted until a plan clears the
  grid box's walls; the final plans are replayed with physics.
- :func:`obstacle_demo` (:mod:`.obstacle`): a free-space reach over the box, an unmodelled box
  obstacle on the learned path, DAgger to a collision-free path.

Both return a JSON-able results dict and, given ``out_dir``, write PNG figures and a JSON file.
Design decisions and their measurements: ``docs/decisions.md``.
"""
from .grasp import default_grasp_task, grasp_demo
from .obstacle import (OBSTACLE_PENETRATION, OBSTACLE_REACH_HEIGHT, obstacle_demo,
                       reach_demonstrations)

__all__ = ["grasp_demo", "obstacle_demo", "default_grasp_task", "reach_demonstrations",
           "OBSTACLE_REACH_HEIGHT", "OBSTACLE_PENETRATION"]
