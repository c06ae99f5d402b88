"""FMU: sensor fault injection on 1 channel (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.sensor import SensorFault1

SensorFault1Slave = slave_class(SensorFault1, "sensor_fault_1")
