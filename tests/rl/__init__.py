"""Tests of the rsl_rl extensions: loss maths, schedules, models, storage, algorithm, export and configs."""
