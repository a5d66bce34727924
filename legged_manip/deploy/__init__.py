"""Deployment runtime: the exported policy at 50 Hz on a small CPU, and the UDP bridge to the robot.

Standalone on purpose: this package imports numpy, the standard library, ``legged_manip.robot`` and
``legged_manip.obs_layout`` (plain Python) and, when a policy is loaded, onnxruntime (``.onnx``) or torch
(TorchScript ``.pt``). It never imports the simulator (``legged_manip.sim``, warp, newton, mujoco) or the training
code (``legged_manip.envs``, ``train``, ``rsl_rl_ext``, rsl_rl); ``tests/deploy/test_imports.py`` checks it.
Install its dependencies alone with ``pip install -r legged_manip/deploy/requirements.txt`` or
``pip install legged-manip[deploy]``.

Nothing here holds robot numbers: every layout, size and default comes from a
:class:`~legged_manip.robot.RobotDescription` passed in (or, for an exported policy, the registered robot its
metadata names, ``"robot"``; ``DEFAULT_ROBOT`` for older exports).

- :mod:`~legged_manip.deploy.layout`: :func:`deploy_layouts` (s_t, observation and action payloads of a robot);
- :mod:`~legged_manip.deploy.runtime`: :class:`PolicyRuntime` (history, last action, joint targets);
- :mod:`~legged_manip.deploy.protocol`: the versioned, checksummed binary messages;
- :mod:`~legged_manip.deploy.bridge`: robot and policy sides of the bridge, the safe stop, a fault injector;
- :mod:`~legged_manip.deploy.policy_node`: the policy process;
- :mod:`~legged_manip.deploy.bench`: inference latency on one CPU core.

The sim-to-sim workflows, which run the runtime against a simulator, live above the simulator in
:mod:`legged_manip.sim2sim`.

See ``docs/deploy.md``.
"""

from legged_manip.deploy.bridge import BridgeCfg, FaultySocket, PolicyServer, RobotBridge
from legged_manip.deploy.layout import DeployLayouts, deploy_layouts
from legged_manip.deploy.protocol import PROTOCOL_VERSION, Codec, Flag, Message, MsgType, decode, encode, payload_widths
from legged_manip.deploy.runtime import DeployCfg, PolicyRuntime, PolicySpec, RobotObservation

__all__ = [
    "PROTOCOL_VERSION",
    "BridgeCfg",
    "Codec",
    "DeployCfg",
    "DeployLayouts",
    "FaultySocket",
    "Flag",
    "Message",
    "MsgType",
    "PolicyRuntime",
    "PolicyServer",
    "PolicySpec",
    "RobotBridge",
    "RobotObservation",
    "decode",
    "deploy_layouts",
    "encode",
    "payload_widths",
]
