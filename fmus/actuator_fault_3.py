"""FMU: actuator fault injection on 3 channels (LOE, gain, bias, stuck, saturation, dead zone, noise, Markov LOE)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.actuator import ActuatorFault3

ActuatorFault3Slave = slave_class(ActuatorFault3, "actuator_fault_3")
