"""Evaluations of the whole-body policy: the pick-up table against a legs + IK baseline, teleop and tag tracking.

- :mod:`~legged_manip.evaluate.pickup`: the supplementary's Table 3 in simulation (``python -m legged_manip.evaluate
  pickup``), with :mod:`~legged_manip.evaluate.trials` (scripted gripper, success, TTC, self-collisions),
  :mod:`~legged_manip.evaluate.points` (goal points), :mod:`~legged_manip.evaluate.report` (the table);
- :mod:`~legged_manip.evaluate.baseline` and :mod:`~legged_manip.evaluate.kinematics`: legs + damped-least-squares IK;
- :mod:`~legged_manip.evaluate.teleop` and :mod:`~legged_manip.evaluate.tags`: the interactive modes of ``play``
  (keyboard teleoperation, simulated AprilTag tracking), driven through :mod:`~legged_manip.evaluate.drive`.
"""
