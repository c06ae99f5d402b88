"""FMU: constant / step / sine / ramp / table signal source."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.sources.signal import SignalSource


class SignalSourceSlave(BlockSlave):
    block_class = SignalSource
    fmu_name = "signal_source"
