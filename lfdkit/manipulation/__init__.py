"""Scripted manipulation demonstrations in robosuite (Lift, Stack, Door with the UR5e).

* :mod:`~lfdkit.manipulation.env`: the environments and what is read from them;
* :mod:`~lfdkit.manipulation.episode`: an episode's per-step arrays and their recorder;
* :mod:`~lfdkit.manipulation.motion`: closed-loop Cartesian moves under the absolute OSC;
* :mod:`~lfdkit.manipulation.demonstrator`: the scripted demonstrators;
* :mod:`~lfdkit.manipulation.robomimic_io`: robomimic-layout HDF5 files;
* :mod:`~lfdkit.manipulation.executor`: replaying a pose + gripper trajectory;
* :mod:`~lfdkit.manipulation.skill`: a skill learnt in task frames and planned at a placement;
* :mod:`~lfdkit.manipulation.record`: ``lfdkit record --task lift|stack|door``.

Nothing here imports robosuite or mujoco until an environment is built.
"""
