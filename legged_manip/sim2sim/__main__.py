"""``python -m legged_manip.sim2sim``: the command of :mod:`legged_manip.sim2sim.run`."""

from legged_manip.cli import run_main
from legged_manip.sim2sim.run import main

if __name__ == "__main__":
    run_main(main)
