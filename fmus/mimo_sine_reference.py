"""FMU: sine reference with its first two derivatives."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.sources.mimo_sine_reference import MimoSineReference

MimoSineReferenceSlave = slave_class(MimoSineReference, "mimo_sine_reference")
