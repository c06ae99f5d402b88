"""FMU: sine reference with its derivatives (spec pure_feedback_arm §6.1)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.sources.arm_reference_sine import SineReference

ArmReferenceSineSlave = slave_class(SineReference, "arm_reference_sine")
