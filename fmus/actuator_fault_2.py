"""FMU: actuator fault injection on 2 channels (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.actuator import ActuatorFault2


class ActuatorFault2Slave(BlockSlave):
    block_class = ActuatorFault2
    fmu_name = "actuator_fault_2"
