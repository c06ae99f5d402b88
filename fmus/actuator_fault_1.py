"""FMU: actuator fault injection on 1 channel (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.actuator import ActuatorFault1

ActuatorFault1Slave = slave_class(ActuatorFault1, "actuator_fault_1")
