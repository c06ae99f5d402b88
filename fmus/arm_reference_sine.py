"""FMU: sine reference with its derivatives (spec pure_feedback_arm §6.1)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.sources.arm_reference_sine import SineReference


class ArmReferenceSineSlave(BlockSlave):
    block_class = SineReference
    fmu_name = "arm_reference_sine"
