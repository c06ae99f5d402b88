"""FMU: one-link robot arm with unmodeled dynamics (spec pure_feedback_arm §6.4)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.arm_one_link import OneLinkArm


class ArmOneLinkSlave(BlockSlave):
    block_class = OneLinkArm
    fmu_name = "arm_one_link"
