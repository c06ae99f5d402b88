"""FMU: sensor fault injection on 3 channels (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.sensor import SensorFault3

SensorFault3Slave = slave_class(SensorFault3, "sensor_fault_3")
