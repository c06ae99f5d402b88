"""FMU: actuator fault injection on 4 channels (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.actuator import ActuatorFault4


class ActuatorFault4Slave(BlockSlave):
    block_class = ActuatorFault4
    fmu_name = "actuator_fault_4"
