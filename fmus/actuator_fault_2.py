"""FMU: actuator fault injection on 2 channels (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.actuator import ActuatorFault2

ActuatorFault2Slave = slave_class(ActuatorFault2, "actuator_fault_2")
