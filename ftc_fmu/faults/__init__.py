"""Fault injection: N-channel actuator and sensor fault blocks (kernel blocks that know only
:mod:`ftc_fmu.core`, no FMI).

FMUs: ``actuator_fault_1`` ... ``actuator_fault_4`` (blocks ``ActuatorFault1..4``) sit on the
controller -> plant line; ``sensor_fault_1`` ... ``sensor_fault_4`` (``SensorFault1..4``) on the
plant -> measurement line. Other channel counts: ``actuator_fault_block(n)``, ``sensor_fault_block(n)``.

Ports
-----
Inputs ``u_1..u_N`` (healthy signal). Outputs ``y_1..y_N`` (faulty signal, direct feedthrough of
``u_i``), ``active_i`` (Boolean ground truth: the fault acts now), ``mode_i`` (Integer: the Markov
mode, 1 = healthy, if the channel runs a chain; else 1 while active, 0 otherwise). Actuator also
``rho_i`` (multiplicative factor applied) and ``bias_i`` (additive bias applied). Sensor also
``f_i = (kappa - 1) u + b`` (equivalent fault, noise excluded; ``y = u + f + noise``), ``kappa_i``,
``bias_i`` (total additive fault) and ``noise_i``. Every per-channel parameter has the suffix
``_<i>``; the block has one ``seed``. All parameters are FMU parameters: changing a fault never
needs a rebuild. Values are checked at set time (ranges, parsed strings); relations between
parameters (a profile leaving [0, 1], ``b_l < b_r``, ``sat_min < sat_max``, ``t_on < t_off``, the
mode count) at reset (FMU: ``exitInitializationMode``, logged; ``doStep`` is then refused).

Activation (``activation_<i>``, when the fault acts; independent of the effect)
----------------------------------------------------------------------------
* ``always``: the whole run (onset ``t_F`` = start time).
* ``window`` (default): ``t_on_<i> <= t < t_off_<i>`` (``t_F = t_on``; ``t_off`` default 1e30 = never).
* ``markov``: while the chain is not in mode 1. Chain: generator ``markov_q_<i>`` (String, rows by
  ``;``, e.g. ``"-1 1; 2 -2"``: ``Q[i,j] >= 0`` is the rate in 1/s from mode i to j, rows sum to
  0 within 1e-9, at most 4 modes), initial mode ``markov_mode0_<i>``. Sampled exactly at
  communication points: mode ``m_k`` holds over ``[t_k, t_k + h)``, then ``U = rng.random()``
  and ``m_{k+1}`` = first j with ``U < sum_{l <= j} P[m_k, l]``, ``P = expm(Q h)`` (closed form for
  2 modes, cached by h). ``t_F`` = the point the chain left mode 1.
* ``probability``: onset ``t_F = t_on - ln(1 - U)/lambda``, ``lambda = -ln(1 - p)/3600`` 1/s with
  ``p = probability_per_hour_<i>`` (probability of a fault within one hour of exposure from
  ``t_on``), ``U`` drawn once at initialization; active for ``t_F <= t < t_off``.

Time profiles (every magnitude ``m`` in rho, gain, bias, kappa; parameters ``m_profile_<i>``,
``m_offset_<i>``, ``m_amplitude_<i>``, ``m_omega_<i>`` [rad/s], ``m_phase_<i>`` [rad], ``m_t0_<i>`` [s])
---------------------------------------------------------------------------------------------------------
With ``tau = t - t0`` (t = absolute time): ``constant`` offset; ``step`` offset, plus amplitude for
``tau >= 0``; ``sine`` ``offset + amplitude sin(omega tau + phase)`` (cosine: phase = pi/2);
``ramp`` ``offset + amplitude max(tau, 0)`` (amplitude = slope per second); ``square``
``offset + amplitude sq(omega tau + phase)``, ``sq = +1`` on the first half period, then -1.

Actuator effects (``effect_<i>``; stages applied in this order while active, else ``y = u``)
-------------------------------------------------------------------------------------------
* ``dead_zone``: ``D(u) = h_r(u)(u - b_r)`` for ``u >= b_r``, 0 for ``b_l < u < b_r``,
  ``h_l(u)(u - b_l)`` for ``u <= b_l``; ``h_l(u) = h_l0 + h_l_sin sin u``, ``h_r(u) = h_r0 + h_r_cos cos u``
  (parameters ``b_l_<i> <= 0``, ``b_r_<i> >= 0``, ``b_l < b_r``, ``h_l0_<i>``, ``h_l_sin_<i>``,
  ``h_r0_<i>``, ``h_r_cos_<i>``, slopes never negative).
* ``loe``: ``v = rho(t) v``, profile ``rho_*`` (default 1), values in [0, 1].
* ``gain``: ``v = (1 + c(t)) v``, profile ``gain_*`` (default 0), any sign (steering gain ``1 + c_t``).
* ``markov_loe``: ``v = scaling[mode] v``, chain ``markov_q_<i>``, ``markov_mode0_<i>``, factors
  ``markov_scaling_<i>`` (String, e.g. ``"1 0.6"``, each in [0, 1]); active only in modes whose
  factor is not 1. At most one of loe, gain, markov_loe.
* ``bias``: ``v = v + b(t)``, profile ``bias_*`` (drift: a ramp; ``b = b0 + b1 cos t``: sine, phase pi/2).
* ``noise``: ``v = v + noise_mean_<i> + noise_std_<i> z_k``, ``z_k ~ N(0, 1)`` one per step.
* ``saturation``: ``v = min(max(v, sat_min_<i>), sat_max_<i>)``.
* ``stuck_hold``: ``y`` = the input at the onset (the communication point the fault became active).
* ``stuck_value``: ``y = stuck_value_<i>``.
* ``delay``: transport delay, ``y_k = u_{k-n}`` with ``n = round(delay_<i> / h)`` whole communication
  steps (ring buffer of the inputs at the last n points, filled from the start of the run); until
  n inputs were seen, ``y = u`` (chain two fault components to delay a faulty command).
* ``none`` (default): ``y = u``; such a channel draws nothing and is never active.
Combine stages with ``+`` (``"loe+bias"``, alias ``"loe_bias"``: the arm's ``rho(t) u + b(t)``;
``"dead_zone+loe"``: ``kappa D(u)``; ``"loe+bias+saturation"``); stuck_* and delay stand alone.
Loss of traction ``(1 - eta_T) u``: ``loe`` with ``rho_offset = 1 - eta_T``.

Sensor kinds (``effect_<i>``; stack with ``+``; while active ``y = kappa u + b + n``, ``f = (kappa - 1) u + b``)
--------------------------------------------------------------------------------------------------------------
* ``bias``: ``b += b(t)``, profile ``bias_*`` (constant after onset: ``bias_offset_<i>``).
* ``drift``: ``b += drift_rate_<i> (t - t_ref)``; ``drift_origin_<i>`` ``onset`` (default): ``t_ref = t_F``;
  ``absolute``: ``t_ref = drift_t_ref_<i>`` (sensor_fault_mimo's literal ``b = lambda t``: 0).
* ``loss_of_accuracy``: ``|b| <= A = loa_amplitude_<i>``; ``loa_shape_<i>`` ``square``:
  ``b += s A sq(t - t_F)``, ``sq = +1`` while ``floor(2 f (t - t_F))`` is even (``f = loa_frequency_<i>``
  in Hz, ``s = loa_initial_sign_<i>``); ``random``: ``b += A (2 U_k - 1)``, one uniform per step.
* ``loss_of_effectiveness``: ``kappa = kappa(t)``, profile ``kappa_*`` (default 1), values in [0, 1].
* ``noise``: ``n += noise_mean_<i> + noise_std_<i> w_k``, ``w_k ~ N(0, 1)`` one per step.
* ``freeze``: ``y`` = the last healthy measurement (of the point before the onset); stands alone.
* Measurement noise, always present and not a fault: ``n += meas_noise_mean_<i> + meas_noise_std_<i> z_k``.

Randomness
----------
Actuator: one ``default_rng(seed)``; at initialization, channels in order draw the probability
onset then ``z_0``; after each step, channels in order draw the Markov uniform then ``z_{k+1}``
(two ``markov_loe`` channels: ``halfcar_suspension.md`` §4.1 exactly, front then rear).
Sensor: channel i's measurement noise ``z_k`` comes from ``default_rng(seed + i - 1)`` alone (one
draw per point: ``seed = 2015`` gives ``sensor_fault_mimo.md``'s streams, ``noise_seed = 2015 +
channel index``, whatever faults are set); its fault's draws (``w``, then the onset or Markov uniform,
then the random loss-of-accuracy uniform) come from ``default_rng([seed, i])``.
Everything random is part of the block state (getFMUstate/setFMUstate reproduce the rest of a run).

The specs' faults (verified against their reference traces in ``tests/test_faults_*.py``)
-------------------------------------------------------------------------------------------
* halfcar §4.1 (``actuator_fault_2``): ``effect_i = "markov_loe"``, ``markov_q_1 = "-1 1; 2 -2"``,
  ``markov_scaling_1 = "1 0.6"``, ``markov_q_2 = "-1.5 1.5; 2 -2"``, ``markov_scaling_2 = "1 0.7"``,
  ``seed = 0``; §4.2 float: ``stuck_value`` 0; drift 100 N/s: ``bias`` ramp, ``bias_t0 = t_on``.
* pure_feedback_arm §4.1: ``"loe+bias"``, ``t_on = 5``, rho sine (0.8, 0.1, omega 1), bias sine
  (0.5, 0.2, phase pi/2).
* high_order_deadzone §4: ``dead_zone`` (Example 2: ``h_l0 0.8, h_l_sin 0.2, h_r0 0.75, h_r_cos 0.2,
  b_l -0.7, b_r 0.5``), ``activation = "always"``; LOE from t_fault: ``"dead_zone+loe"`` with a rho step.
* agv §4: steering ``gain`` sine (amplitude 0.8, omega 1), ``activation = "always"``; traction
  ``loe`` with ``rho_offset = 1 - eta_T``.
* sensor_fault_mimo §4 (``sensor_fault_1`` per pendulum gyro, ``sensor_fault_3`` for the quadrotor,
  ``seed = 2015``, ``meas_noise_mean/std``): bias ``bias_offset``; drift ``drift_rate``,
  ``drift_origin = "absolute"``, ``drift_t_ref = 0``; loss of accuracy square ``loa_amplitude``,
  ``loa_frequency``; LOE ``kappa_offset``; Fig. 8 yaw ``"loss_of_accuracy+loss_of_effectiveness"``
  from 15 s with a kappa step (offset 1, amplitude -0.7, t0 30).
"""

from .activation import ACTIVATIONS, hazard_rate, onset_time
from .actuator import (ActuatorFault, ActuatorFault1, ActuatorFault2, ActuatorFault3, ActuatorFault4,
                       actuator_fault_block)
from .channels import MAX_CHANNELS
from .effects import ACTUATOR_EFFECTS, SENSOR_EFFECTS, dead_zone
from .markov import MAX_MODES, MarkovChain, parse_generator, stationary_distribution, transition_matrix
from .profiles import PROFILE_KINDS, Profile
from .sensor import SensorFault, SensorFault1, SensorFault2, SensorFault3, SensorFault4, sensor_fault_block

__all__ = ["ActuatorFault", "ActuatorFault1", "ActuatorFault2", "ActuatorFault3", "ActuatorFault4",
           "actuator_fault_block", "SensorFault", "SensorFault1", "SensorFault2", "SensorFault3", "SensorFault4",
           "sensor_fault_block", "Profile", "PROFILE_KINDS", "MarkovChain", "parse_generator",
           "stationary_distribution", "transition_matrix", "ACTIVATIONS", "hazard_rate", "onset_time",
           "ACTUATOR_EFFECTS", "SENSOR_EFFECTS", "dead_zone", "MAX_CHANNELS", "MAX_MODES"]
