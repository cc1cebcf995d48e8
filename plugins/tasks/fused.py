"""The fused path of the sensorimotor loop (being written): until its kernels land it is the generic path."""

from plugins.tasks.loop import SensorimotorLoop


class FusedLoop(SensorimotorLoop):
    pass
