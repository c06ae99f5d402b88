"""The observer matrices of the detection scenarios, derived from the plants' parameters.

    python scenarios/detection/derive_models.py          # prints the observer parameters of both

Each plant integrates ``x' = A_c x + B_c u`` with RK4 in ``substeps`` sub-steps per communication
step ``h`` (force held), so its exact discrete map is the matrix polynomial of
``ftc_fmu.detectors.rk4_discrete_model`` (``Ad = P^n``, ``Bd = (I + ... + P^{n-1}) Q dt B_c`` with
``P = I + M + M^2/2 + M^3/6 + M^4/24``, ``Q = I + M/2 + M^2/6 + M^3/24``, ``M = A_c h / n``): the
observer's model is the plant itself, to round-off. The gain ``L`` is the steady-state Kalman
predictor gain ``L = Ad P C' (C P C' + R)^-1`` of the discrete Riccati equation with process noise
``Q = Bd Bd' q_force`` (force disturbances) and measurement noise ``R = diag(resolution^2)``: a
design choice (any L with ``A - L C`` stable keeps the residual at zero without a fault).

For a residual evaluated against measurement noise (``demo_noise_ewma.toml``) the residual's
standard deviation without fault follows from the same model: with white measurement noise ``d``
of standard deviation ``sigma`` on ``y = C x + d`` the observer error obeys
``e+ = (A - L C) e - L d`` and the residual is ``r = C e + d`` (``e_k`` independent of ``d_k``), so
``var(r) = sigma^2 (C S C' + 1)`` with ``S`` the solution of the discrete Lyapunov equation
``S = (A - L C) S (A - L C)' + L L'`` (:func:`residual_standard_deviation`).

``tests/test_detection_scenarios.py`` checks that the scenario files hold exactly these texts.
"""

from __future__ import annotations

from typing import Dict, Sequence, Tuple

import numpy as np
from scipy.linalg import solve_discrete_are, solve_discrete_lyapunov

from ftc_fmu.detectors import number_rows, rk4_discrete_model

#: demo loop (scenarios/demo.toml): the mass-spring-damper m x'' + c x' + k x = f, 1 ms, RK4 x 10
DEMO = {"m": 1.0, "c": 0.4, "k": 4.0, "h": 1e-3, "substeps": 10}
#: what the demo observer measures (position x) and the resolution its residual is scaled by (m)
DEMO_RESOLUTION = (1e-4,)

#: half-car (shared/specs/halfcar_suspension.md §2.3) with its linear parameter set: no cubic
#: spring terms (k_fn = k_rn = 0) and symmetric dampers (b_fe = b_fc = b_re = b_rc = 1000 N s/m,
#: the base set's linear damping), tyre dampers 0 (the spec's default); 1 ms, RK4 x 10
HALFCAR = {"m_body": 690.0, "i_pitch": 1222.0, "m_f": 40.0, "m_r": 45.0, "a": 1.3, "b": 1.5,
           "k_fl": 18000.0, "k_rl": 22000.0, "b_f": 1000.0, "b_r": 1000.0, "k_tf": 200000.0, "k_tr": 200000.0,
           "h": 1e-3, "substeps": 10}
#: the four measurements of the half-car controller (z_c m, dz_c m/s, phi rad, dphi rad/s) and
#: the resolutions their residuals are scaled by
HALFCAR_RESOLUTION = (1e-4, 1e-3, 1e-4, 1e-3)


def demo_continuous(m: float, c: float, k: float, **_: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A_c, B_c, C)`` of the mass-spring-damper, state ``(x, v)``, input f, measured x."""
    return (np.array([[0.0, 1.0], [-k / m, -c / m]]), np.array([[0.0], [1.0 / m]]), np.array([[1.0, 0.0]]))


def halfcar_continuous(m_body: float, i_pitch: float, m_f: float, m_r: float, a: float, b: float, k_fl: float,
                       k_rl: float, b_f: float, b_r: float, k_tf: float, k_tr: float,
                       **_: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A_c, B_c, C)`` of the linear half-car (spec §2.2 with k_fn = k_rn = 0, one damper slope per
    axle, flat road), state ``(z_c, dz_c, phi, dphi, z_f, dz_f, z_r, dz_r)``, inputs ``(u_f, u_r)``,
    measured ``(z_c, dz_c, phi, dphi)``.

    With ``F_f = k_fl (z_c + a phi - z_f) + b_f (dz_c + a dphi - dz_f)`` (front suspension force,
    same for the rear with ``-b``, ``k_rl``, ``b_r``) and tyre forces ``k_tf z_f``, ``k_tr z_r``::

        M ddz_c = -F_f - F_r + u_f + u_r          I ddphi = a (u_f - F_f) - b (u_r - F_r)
        m_f ddz_f = F_f - k_tf z_f - u_f          m_r ddz_r = F_r - k_tr z_r - u_r
    """
    # the suspension forces as rows over the state: F_f = sf . x, F_r = sr . x
    sf = np.array([k_fl, b_f, a * k_fl, a * b_f, -k_fl, -b_f, 0.0, 0.0])
    sr = np.array([k_rl, b_r, -b * k_rl, -b * b_r, 0.0, 0.0, -k_rl, -b_r])
    tyre_f = np.array([0.0, 0.0, 0.0, 0.0, k_tf, 0.0, 0.0, 0.0])
    tyre_r = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k_tr, 0.0])
    a_c = np.zeros((8, 8))
    for position in (0, 2, 4, 6):
        a_c[position, position + 1] = 1.0
    a_c[1] = (-sf - sr) / m_body
    a_c[3] = (-a * sf + b * sr) / i_pitch
    a_c[5] = (sf - tyre_f) / m_f
    a_c[7] = (sr - tyre_r) / m_r
    b_c = np.zeros((8, 2))
    b_c[1] = (1.0 / m_body, 1.0 / m_body)
    b_c[3] = (a / i_pitch, -b / i_pitch)
    b_c[5, 0] = -1.0 / m_f
    b_c[7, 1] = -1.0 / m_r
    c = np.zeros((4, 8))
    c[0, 0] = c[1, 1] = c[2, 2] = c[3, 3] = 1.0
    return a_c, b_c, c


def kalman_predictor_gain(ad: np.ndarray, bd: np.ndarray, c: np.ndarray, force_variance: float,
                          resolution: Sequence[float]) -> np.ndarray:
    """``L = Ad P C' (C P C' + R)^-1`` of the steady-state Kalman predictor (``A - L C`` stable)."""
    q = bd @ bd.T * force_variance + np.eye(ad.shape[0]) * 1e-12
    r = np.diag(np.square(resolution))
    p = solve_discrete_are(ad.T, c.T, q, r)
    return ad @ p @ c.T @ np.linalg.inv(c @ p @ c.T + r)


def observer_parameters(a_c: np.ndarray, b_c: np.ndarray, c: np.ndarray, h: float, substeps: int,
                        gain: np.ndarray, x0: Sequence[float]) -> Dict[str, str]:
    """The ``observer_residual`` parameters of the RK4-exact model with gain ``gain``."""
    ad, bd = rk4_discrete_model(a_c, b_c, h, substeps)
    return {"A": number_rows(ad), "B": number_rows(bd), "C": number_rows(c), "D": "0", "L": number_rows(gain),
            "x_hat0": number_rows([x0])}


def demo_observer() -> Dict[str, str]:
    """The demo loop's observer: position measured, force disturbances of 1 N^2 against 0.1 mm."""
    a_c, b_c, c = demo_continuous(**DEMO)
    ad, bd = rk4_discrete_model(a_c, b_c, DEMO["h"], DEMO["substeps"])
    gain = kalman_predictor_gain(ad, bd, c, 1.0, DEMO_RESOLUTION)
    return observer_parameters(a_c, b_c, c, DEMO["h"], DEMO["substeps"], gain, (0.0, 0.0))


def residual_standard_deviation(observer: Dict[str, str], noise_std: float) -> float:
    """Standard deviation of ``r = y - C x_hat`` (unit of y) of the single-output observer
    ``observer`` (its parameter texts) without fault, under white measurement noise of standard
    deviation ``noise_std`` on y: ``noise_std sqrt(C S C' + 1)``, ``S = F S F' + L L'``, ``F = A - L C``."""
    a, c, gain = (np.array([[float(v) for v in row.split()] for row in observer[key].split(";")])
                  for key in ("A", "C", "L"))
    if c.shape[0] != 1:
        raise ValueError(f"residual_standard_deviation is for one measured output; C has {c.shape[0]} rows")
    covariance = solve_discrete_lyapunov(a - gain @ c, gain @ gain.T)
    return float(noise_std * np.sqrt((c @ covariance @ c.T)[0, 0] + 1.0))


def demo_noise_ewma() -> Dict[str, float]:
    """The EWMA parameters of ``demo_noise_ewma.toml``: the demo observer (its gain is the Kalman
    gain for the 0.1 mm measurement noise that scenario adds), the residual scaled by that noise's
    standard deviation, ``ewma_sigma_1`` = the residual's standard deviation in those units."""
    sigma = DEMO_RESOLUTION[0]
    return {"scale_1": sigma, "ewma_sigma_1": residual_standard_deviation(demo_observer(), sigma) / sigma}


def halfcar_observer() -> Dict[str, str]:
    """The half-car observer: the controller's four measurements, force disturbances of (100 N)^2,
    started at the plant's initial state (z_c = 0.01 m, phi = 0.01 rad, spec §2.4)."""
    a_c, b_c, c = halfcar_continuous(**HALFCAR)
    ad, bd = rk4_discrete_model(a_c, b_c, HALFCAR["h"], HALFCAR["substeps"])
    gain = kalman_predictor_gain(ad, bd, c, 1.0, HALFCAR_RESOLUTION)
    return observer_parameters(a_c, b_c, c, HALFCAR["h"], HALFCAR["substeps"], gain,
                               (0.01, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0))


def halfcar_road_inputs(m_f: float, m_r: float, k_tf: float, k_tr: float, **_: float) -> np.ndarray:
    """The columns of ``B_c`` of the road heights ``(z0_f, z0_r)`` (m): the tyre forces
    ``k_tf (z_f - z0_f)``, ``k_tr (z_r - z0_r)`` on the unsprung masses (tyre dampers 0)."""
    road = np.zeros((8, 2))
    road[5, 0] = k_tf / m_f
    road[7, 1] = k_tr / m_r
    return road


def halfcar_road_observer() -> Dict[str, str]:
    """The observer of :func:`halfcar_observer` (the same A, C, L, x_hat0) with the road heights
    under the tyres as two further inputs (``u_3 = z0_f``, ``u_4 = z0_r``: the tyre forces
    ``k_tf (z_f - z0_f)``, ``k_tr (z_r - z0_r)``, tyre dampers 0), held over each step (the plant
    extrapolates the road linearly over a step: a model error of the order of ``k_t dz0 h / 2``)."""
    a_c, b_c, c = halfcar_continuous(**HALFCAR)
    parameters = halfcar_observer()
    _, bd = rk4_discrete_model(a_c, np.hstack([b_c, halfcar_road_inputs(**HALFCAR)]), HALFCAR["h"],
                               HALFCAR["substeps"])
    parameters["B"] = number_rows(bd)
    return parameters


def main() -> None:
    for name, parameters in (("demo_observer.toml", demo_observer()),
                             ("halfcar_markov_observer.toml", halfcar_observer()),
                             ("halfcar_s1_markov_observer.toml", halfcar_road_observer())):
        print(f"# {name}: [components.observer] parameters")
        for key, text in parameters.items():
            print(f'{key} = "{text}"')
        print()
    print("# demo_noise_ewma.toml: the observer of demo_observer.toml; [components.detector] parameters")
    for key, value in demo_noise_ewma().items():
        print(f"{key} = {value!r}")


if __name__ == "__main__":
    main()
