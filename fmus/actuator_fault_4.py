"""FMU: actuator fault injection on 4 channels (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.actuator import ActuatorFault4

ActuatorFault4Slave = slave_class(ActuatorFault4, "actuator_fault_4")
