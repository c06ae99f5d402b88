"""FMU: square wave source (disturbance, wind rates)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.sources.mimo_square_wave import MimoSquareWaveSource

MimoSquareWaveSourceSlave = slave_class(MimoSquareWaveSource, "mimo_square_wave_source")
