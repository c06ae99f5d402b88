"""Fault detection: residual generators and residual evaluators, as blocks (pure numpy, no FMI).

FMUs: ``observer_residual`` (block :class:`ObserverResidual`): a discrete Luenberger observer of
an LTI model given as parameters, whose residual ``r = y - y_hat`` is zero (to round-off) while
the plant follows the model; ``residual_evaluator_1`` ... ``residual_evaluator_4`` (blocks
``ResidualEvaluator1..4``): per channel a threshold with hysteresis, a two-sided CUSUM or an EWMA
of the normalised residual, with persistence, alarms and isolation. Other channel counts:
:func:`residual_evaluator_block`. The discrete models an observer needs for our RK4 plants:
:mod:`ftc_fmu.detectors.discretisation`.
"""

from .discretisation import number_rows, rk4_discrete_model, zoh_discrete_model
from .evaluator import (METHODS, ResidualEvaluator, ResidualEvaluator1, ResidualEvaluator2, ResidualEvaluator3,
                        ResidualEvaluator4, residual_evaluator_block)
from .observer import MAX_INPUTS, MAX_OUTPUTS, MAX_STATES, ObserverResidual

__all__ = ["ObserverResidual", "MAX_STATES", "MAX_INPUTS", "MAX_OUTPUTS", "ResidualEvaluator", "ResidualEvaluator1",
           "ResidualEvaluator2", "ResidualEvaluator3", "ResidualEvaluator4", "residual_evaluator_block", "METHODS",
           "rk4_discrete_model", "zoh_discrete_model", "number_rows"]
