"""FMU: finite-time adaptive fuzzy DSC fault-tolerant controller of the one-link arm (spec pure_feedback_arm §6.2)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.arm_ft_fuzzy_dsc import ArmFtFuzzyController

ArmFtFuzzyControllerSlave = slave_class(ArmFtFuzzyController, "arm_ft_fuzzy_controller")
