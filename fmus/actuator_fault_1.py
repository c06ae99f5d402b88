"""FMU: actuator fault injection on 1 channel (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.actuator import ActuatorFault1


class ActuatorFault1Slave(BlockSlave):
    block_class = ActuatorFault1
    fmu_name = "actuator_fault_1"
