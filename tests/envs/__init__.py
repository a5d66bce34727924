"""Tests of the task-side maths: commands, rewards, terminations, observations, randomization, configs."""
