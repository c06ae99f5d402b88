"""FMU: sensor fault injection on 2 channels (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.sensor import SensorFault2


class SensorFault2Slave(BlockSlave):
    block_class = SensorFault2
    fmu_name = "sensor_fault_2"
