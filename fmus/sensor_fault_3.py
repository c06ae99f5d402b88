"""FMU: sensor fault injection on 3 channels (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.sensor import SensorFault3


class SensorFault3Slave(BlockSlave):
    block_class = SensorFault3
    fmu_name = "sensor_fault_3"
