"""FMU: finite-time adaptive fuzzy DSC fault-tolerant controller of the one-link arm (spec pure_feedback_arm §6.2)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.arm_ft_fuzzy_dsc import ArmFtFuzzyController


class ArmFtFuzzyControllerSlave(BlockSlave):
    block_class = ArmFtFuzzyController
    fmu_name = "arm_ft_fuzzy_controller"
