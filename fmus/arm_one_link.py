"""FMU: one-link robot arm with unmodeled dynamics (spec pure_feedback_arm §6.4)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.arm_one_link import OneLinkArm

ArmOneLinkSlave = slave_class(OneLinkArm, "arm_one_link")
