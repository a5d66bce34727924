"""Sim-to-sim: the deploy runtime (:mod:`legged_manip.deploy`) driving a simulated robot instead of a real one.

- :mod:`~legged_manip.sim2sim.run`: the simulator as the robot process, over the UDP bridge, and the command
  ``python -m legged_manip.sim2sim <run> [--sim newton|mujoco]``;
- :mod:`~legged_manip.sim2sim.mujoco_robot`: the robot in plain MuJoCo C (the model of :mod:`legged_manip.sim.mjcf`,
  the task's PD and action delay);
- :mod:`~legged_manip.sim2sim.mujoco_commands`: the velocity-command table there (``--sim mujoco``);
- :mod:`~legged_manip.sim2sim.compare_mujoco`: that model stepped beside the Newton one.

These import the simulator, torch and mujoco; the runtime they drive imports none of them (``docs/deploy.md``).
"""
