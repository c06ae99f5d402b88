"""FMU: sensor fault injection on 2 channels (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.sensor import SensorFault2

SensorFault2Slave = slave_class(SensorFault2, "sensor_fault_2")
