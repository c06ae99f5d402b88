"""FMU: two-tone reference y_d = a_1 sin(w_1 t + phi_1) + a_2 cos(w_2 t + phi_2) (high-order dead-zone system)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.sources.hosys_two_tone import TwoToneReference


class HosysTwoToneReferenceSlave(BlockSlave):
    block_class = TwoToneReference
    fmu_name = "hosys_two_tone_reference"
