"""FMU: square wave source (disturbance, wind rates)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.sources.mimo_square_wave import MimoSquareWaveSource


class MimoSquareWaveSourceSlave(BlockSlave):
    block_class = MimoSquareWaveSource
    fmu_name = "mimo_square_wave_source"
