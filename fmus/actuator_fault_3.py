"""FMU: actuator fault injection on 3 channels (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.actuator import ActuatorFault3


class ActuatorFault3Slave(BlockSlave):
    block_class = ActuatorFault3
    fmu_name = "actuator_fault_3"
