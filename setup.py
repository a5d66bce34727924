"""Installation script for legged-manip.

The simulation stack (warp-lang, newton, mujoco, mujoco-warp) and rsl-rl-lib are pinned together because
their APIs move fast; torch is a range so that GPU users keep the CUDA build they already have.
"""

from setuptools import find_packages, setup

SIM_STACK = [
    "warp-lang==1.20.1",
    "newton==1.8.0",
    "mujoco==3.17.0",
    "mujoco-warp==3.17.0",
]

setup(
    name="legged-manip",
    version="0.1.0",
    description="Unified whole-body policy for a legged manipulator (Go1 + WidowX 250s) on Newton and rsl-rl.",
    python_requires=">=3.11",
    packages=find_packages(include=["legged_manip", "legged_manip.*", "rsl_rl_ext", "rsl_rl_ext.*", "confcheck"]),
    include_package_data=True,
    install_requires=[
        *SIM_STACK,
        "rsl-rl-lib==6.1.0",
        "torch>=2.6",
        "tensordict==0.15.7",  # accepts torch>=2.11, so the CPU 2.13.0 build stays
        "yourdfpy",
        "gymnasium",
        "numpy",
        "rerun-sdk",
        "tyro",
        "pyyaml",
        "matplotlib",
        "onnx",
        "onnxruntime",
    ],
    extras_require={
        "video": ["imageio-ffmpeg"],  # an ffmpeg binary for `play --video FILE.mp4` (.gif needs nothing more)
        # The policy runtime alone (legged_manip/deploy/requirements.txt); TorchScript policies also need torch
        "deploy": ["numpy", "onnxruntime"],
        "dev": ["pytest", "ruff", "imageio-ffmpeg"],
    },
)
