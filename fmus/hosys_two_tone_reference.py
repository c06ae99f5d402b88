"""FMU: two-tone reference y_d = a_1 sin(w_1 t + phi_1) + a_2 cos(w_2 t + phi_2) (high-order dead-zone system)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.sources.hosys_two_tone import TwoToneReference

HosysTwoToneReferenceSlave = slave_class(TwoToneReference, "hosys_two_tone_reference")
