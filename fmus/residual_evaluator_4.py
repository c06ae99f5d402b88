"""FMU: residual evaluation on 4 channels (threshold with hysteresis, CUSUM, EWMA; persistence, alarms, isolation)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.detectors.evaluator import ResidualEvaluator4

ResidualEvaluator4Slave = slave_class(ResidualEvaluator4, "residual_evaluator_4")
