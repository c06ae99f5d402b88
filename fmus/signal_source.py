"""FMU: constant / step / sine / ramp / table signal source."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.sources.signal import SignalSource

SignalSourceSlave = slave_class(SignalSource, "signal_source")
