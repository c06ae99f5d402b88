"""FMU-level checks of the mimo system with FMPy (spec ``sensor_fault_mimo.md`` §7.3 unit/FMU checks).

The generic ``tests/test_fmu_layer.py`` validates every FMU (fmpy validate, model structure,
documentation). Here: the plant, sensor-fault and controller FMU checks of §7.3, state save and
restore of the AFTC, and short closed loops driven through FMPy that equal the monolithic
BlockDiagram of the same scenario bit for bit.
"""

from __future__ import annotations

import math
from contextlib import ExitStack

import numpy as np
import pytest

from ftc_fmu.core.ops import FLOAT_OPS
from ftc_fmu.plants.mimo_quadrotor import rotor_speed_disturbance

from .fmi_helpers import open_fmu
from .test_mimo_scenarios import AXES, SCENARIO_DIR, monolithic_run

H = 1e-3


def _rk4(f, x, h):
    k1 = f(x); k2 = f(x + h / 2 * k1); k3 = f(x + h / 2 * k2); k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# ---------------------------------------------------------------------- plants
def test_pendulum_plant_fmu_step_from_random_states_follows_eq_50(fmu):
    """One FMU step from a random state with random u, d equals RK4 on the spec's equation (1e-12).

    RK4 combines four evaluations of the derivative, so an error in it shows up in the step.
    """
    rng = np.random.default_rng(7)
    for convention in (0, 1):
        for _ in range(5):
            x0 = rng.uniform(-1.2, 1.2, 2)
            u, d = rng.uniform(-50, 50), rng.uniform(-0.5, 0.5)

            def f(x):
                c, s = math.cos(x[0]), math.sin(x[0])
                den = 0.1 * 0.5 * c * c - 4.0 / 3.0 * 1.1 * 0.5
                g = c / den * (1.0 if convention == 0 else -1.0)
                return np.array([x[1], (0.1 * 0.5 * x[1] ** 2 * c * s - 1.1 * 9.8 * s) / den + g * u + d])

            with open_fmu(fmu("mimo_pendulum_plant")) as plant:
                plant.initialize(theta_0=x0[0], theta_dot_0=x0[1], g_convention=convention)
                plant.set(u=u, d=d)
                assert plant.get("theta", "theta_dot") == list(x0)
                plant.fmu.doStep(0.0, H)
                got = np.array(plant.get("theta", "theta_dot"))
            assert np.max(np.abs(got - _rk4(f, x0, H))) <= 1e-12


def test_pendulum_plant_fmu_falls_with_the_linearised_rate(fmu):
    """u = 0, d = 0, theta_0 = 0.1 rad: |theta| grows, arccosh(theta/0.1)/t = 3.97 1/s (1 %, see
    test_mimo_blocks for the small-angle bound)."""
    with open_fmu(fmu("mimo_pendulum_plant")) as plant:
        plant.initialize(theta_0=0.1)
        angles = [plant.get("theta")[0]]
        for k in range(200):
            plant.fmu.doStep(k * H, H)
            angles.append(plant.get("theta")[0])
    assert np.all(np.diff(angles) > 0)
    assert math.acosh(angles[-1] / 0.1) / 0.2 == pytest.approx(math.sqrt(15.7756), rel=0.01)


def test_quadrotor_plant_fmu_step_follows_eq_52(fmu):
    """One FMU step from a random attitude with random commands and wind equals RK4 on eq. (52)
    with Omega_r from the mixer inversion (1e-12), and omega_r reports it after the step."""
    rng = np.random.default_rng(8)
    ix, iy, iz, jr, arm = 3.82e-3, 3.82e-3, 7.13e-3, 2.8e-5, 0.205
    kp, kt, ks = 5.56e-3, 5.56e-3, 6.35e-3
    for _ in range(5):
        x0 = rng.uniform(-0.5, 0.5, 6)
        u = rng.uniform(-0.1, 0.1, 2).tolist() + [rng.uniform(-0.03, 0.03)]
        wind = rng.uniform(-1.0, 1.0, 3)
        om = rotor_speed_disturbance(FLOAT_OPS, *u, 2.98e-5, 3.23e-7, 0.4, 9.81)

        def f(x):
            p, q, r = x[1], x[3], x[5]
            return np.array([p, (iy - iz) / ix * q * r - jr / ix * om * q - kp / ix * p + arm / ix * u[0] + kp / ix * wind[0],
                             q, (iz - ix) / iy * p * r - jr / iy * om * p - kt / iy * q + arm / iy * u[1] + kt / iy * wind[1],
                             r, (ix - iy) / iz * p * q - ks / iz * r + u[2] / iz + ks / iz * wind[2]])

        names = ["phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot"]
        with open_fmu(fmu("mimo_quadrotor_attitude_plant")) as plant:
            plant.initialize(**{f"{n}_0": v for n, v in zip(names, x0)})
            plant.set(u_phi=u[0], u_theta=u[1], u_psi=u[2], wind_rate_phi=wind[0], wind_rate_theta=wind[1],
                      wind_rate_psi=wind[2])
            assert plant.get("omega_r") == [0.0]
            assert plant.get("omega_r_now")[0] == pytest.approx(om, rel=1e-12)
            plant.fmu.doStep(0.0, H)
            got = np.array(plant.get(*names))
            assert plant.get("omega_r")[0] == pytest.approx(om, rel=1e-12)
        assert np.max(np.abs(got - _rk4(f, x0, H))) <= 1e-12


# ---------------------------------------------------------------------- sensor fault (fault library)
SENSOR_CASES = {
    "bias": (dict(effect_1="bias", t_on_1=0.5, bias_offset_1=1.0), lambda t: 2.0 + 1.0),
    "drift": (dict(effect_1="drift", t_on_1=0.5, drift_rate_1=0.05, drift_origin_1="absolute", drift_t_ref_1=0.0),
              lambda t: 2.0 + 0.05 * t),
    "loa": (dict(effect_1="loss_of_accuracy", t_on_1=0.5, loa_amplitude_1=0.5, loa_frequency_1=2.0),
            lambda t: 2.0 + 0.5 * (1.0 if math.floor(2 * 2.0 * (t - 0.5) + 1e-9) % 2 == 0 else -1.0)),
    "loe": (dict(effect_1="loss_of_effectiveness", t_on_1=0.5, kappa_offset_1=0.25), lambda t: 2.0 * 0.25),
    "loa+loe": (dict(effect_1="loss_of_accuracy+loss_of_effectiveness", t_on_1=0.5, loa_amplitude_1=0.5,
                     loa_frequency_1=2.0, kappa_offset_1=0.75),
                lambda t: 0.75 * 2.0 + 0.5 * (1.0 if math.floor(2 * 2.0 * (t - 0.5) + 1e-9) % 2 == 0 else -1.0)),
}


@pytest.mark.parametrize("kind", SENSOR_CASES)
def test_sensor_fault_fmu_kinds_with_the_velocity_held_at_2(fmu, kind):
    """§7.3: velocity_true = 2 rad/s held; healthy before t_on = 0.5 s, the kind's formula from t_on on
    (+A right after t_on for the loss of accuracy, 2 Hz square wave), and f = (kappa - 1) x + b."""
    parameters, formula = SENSOR_CASES[kind]
    with open_fmu(fmu("sensor_fault_1")) as gyro:
        gyro.initialize(**parameters)
        gyro.set(u_1=2.0)
        for k in range(1500):
            t = k * H
            y, f, kappa, bias = gyro.get("y_1", "f_1", "kappa_1", "bias_1")
            want = 2.0 if t < 0.5 - 1e-9 else formula(t)
            assert y == pytest.approx(want, abs=1e-12), (kind, t)
            assert f == (kappa - 1.0) * 2.0 + bias
            assert y == 2.0 + f
            gyro.fmu.doStep(t, H)
    if kind in ("loa", "loa+loe"):
        assert formula(0.5) - formula(0.76) == pytest.approx(1.0)  # +A first, -A after a quarter period


def test_sensor_fault_fmu_noise_statistics_over_1e5_steps(fmu):
    """Noise sample mean and standard deviation over 1e5 steps within 2 % of (0.025, 0.05) rad/s.

    The quadrotor's yaw-gyro values: the sample mean's standard error is 0.05/sqrt(1e5) = 1.6e-4
    = 0.6 % of 0.025, the standard deviation's 0.05/sqrt(2e5) = 0.2 %; so 2 % is three standard
    errors for the mean. (For the pendulum's mean 0.01 the standard error alone is 1.6 %.)
    """
    with open_fmu(fmu("sensor_fault_1")) as gyro:
        gyro.initialize(seed=2017, meas_noise_mean_1=0.025, meas_noise_std_1=0.05)
        gyro.set(u_1=2.0)
        vr = [gyro.vr["y_1"]]
        samples = np.empty(100_000)
        for k in range(samples.size):
            samples[k] = gyro.fmu.getReal(vr)[0] - 2.0
            gyro.fmu.doStep(k * H, H)
    assert samples[0] == pytest.approx(0.025 + 0.05 * np.random.default_rng(2017).standard_normal(), abs=1e-15)
    assert abs(samples.mean() - 0.025) <= 0.02 * 0.025
    assert abs(samples.std() - 0.05) <= 0.02 * 0.05


# ---------------------------------------------------------------------- controllers
@pytest.mark.parametrize("name, convention, u0, e2", [("mimo_pendulum_ab_aftc", 0, -37.48, -3.2),
                                                      ("mimo_pendulum_ab_aftc", 1, 37.48, -3.2),
                                                      ("mimo_pendulum_bsmc", 0, -26.96, -3.5),
                                                      ("mimo_pendulum_bsmc", 1, 26.96, -3.5)])
def test_pendulum_controller_fmus_initial_step(fmu, name, convention, u0, e2):
    """§7.3: at t = 0 with y = (-0.5, 0), y_ref = (0, 1, 0)."""
    with open_fmu(fmu(name)) as ctrl:
        ctrl.initialize(g_convention=convention)
        ctrl.set(y1_meas=-0.5, y2_meas=0.0, y_ref=0.0, y_ref_dot=1.0, y_ref_ddot=0.0)
        u, got_e2 = ctrl.get("u", "e2")
    assert u == pytest.approx(u0, abs=5e-3)
    assert got_e2 == pytest.approx(e2, abs=1e-12)


def test_aftc_fmu_state_restore_reproduces_the_rest_of_the_run(fmu):
    with open_fmu(fmu("mimo_quadrotor_ab_aftc")) as ctrl:
        ctrl.initialize()

        def run(k0, n):
            trace = []
            for k in range(k0, k0 + n):
                ctrl.set(**{f"y2_meas_{a}": 0.1 * math.sin(0.01 * k + i) for i, a in enumerate(AXES)}, omega_r=3.0)
                trace.append(ctrl.get("u_phi", "fs_hat_theta", "delta_hat_psi"))
                ctrl.fmu.doStep(k * H, H)
            return trace

        run(0, 300)
        state = ctrl.fmu.getFMUstate()
        first = run(300, 300)
        ctrl.fmu.setFMUstate(state)
        second = run(300, 300)
        ctrl.fmu.setFMUstate(ctrl.fmu.deSerializeFMUstate(ctrl.fmu.serializeFMUstate(state)))
        third = run(300, 300)
        ctrl.fmu.freeFMUstate(state)
    assert first == second == third
    assert len({tuple(r) for r in first}) > 1


# ---------------------------------------------------------------------- closed loops through FMPy
def test_pendulum_loop_through_fmpy_equals_the_monolithic_diagram(fmu):
    """pend_bias's AB-AFTC loop with the bias moved to t_on = 1 s, noise on, 2 s, driven by hand in
    the order of spec §6.1 (sources, plant, gyro, controller, plant inputs, doStep all): every
    recorded value equals the BlockDiagram's bit for bit."""
    names = {"ref": "mimo_sine_reference", "dist": "mimo_square_wave_source", "plant": "mimo_pendulum_plant",
             "gyro": "sensor_fault_1", "ctrl": "mimo_pendulum_ab_aftc"}
    gyro_parameters = dict(seed=2015, meas_noise_mean_1=0.01, meas_noise_std_1=0.05, effect_1="bias", t_on_1=1.0,
                           bias_profile_1="constant", bias_offset_1=1.0)
    steps = 2000
    trace = np.empty((steps + 1, 5))
    with ExitStack() as stack:
        handles = {key: stack.enter_context(open_fmu(fmu(name), key)) for key, name in names.items()}
        ref, dist, plant, gyro, ctrl = (handles[k] for k in names)
        ref.initialize(amplitude=1.0, omega=1.0)
        dist.initialize(amplitude=0.1, frequency=0.2)
        plant.initialize(theta_0=-0.5)
        gyro.initialize(**gyro_parameters)
        ctrl.initialize(alpha1=1.0, beta1=8.0)
        for k in range(steps + 1):
            t = k * H
            yd, yd1, yd2 = ref.get("y_ref", "y_ref_dot", "y_ref_ddot")
            d = dist.get("value")[0]
            theta, theta_dot = plant.get("theta", "theta_dot")
            gyro.set(u_1=theta_dot)
            y2, f = gyro.get("y_1", "f_1")
            ctrl.set(y1_meas=theta, y2_meas=y2, y_ref=yd, y_ref_dot=yd1, y_ref_ddot=yd2)
            u, fs_hat = ctrl.get("u", "fs_hat")
            plant.set(u=u, d=d)
            trace[k] = (theta, y2, f, u, fs_hat)
            if k < steps:
                for handle in handles.values():
                    handle.fmu.doStep(t, H)
    mono = monolithic_run("pend_bias", overrides={"gyro_aftc.t_on_1": 1.0, "gyro_bsmc.t_on_1": 1.0}, stop=2.0,
                          record=["plant_aftc.theta", "gyro_aftc.y_1", "gyro_aftc.f_1", "aftc.u", "aftc.fs_hat"])
    expected = np.column_stack([mono[s] for s in ("plant_aftc.theta", "gyro_aftc.y_1", "gyro_aftc.f_1", "aftc.u",
                                                  "aftc.fs_hat")])
    assert np.array_equal(trace, expected)
    assert trace[-1, 2] == 1.0 and trace[999, 2] == 0.0  # the bias is on from t = 1 s


# ---------------------------------------------------------------------- native FMUs in the closed loop
@pytest.mark.parametrize("name, stop", [("pend_loa", 3.0), ("quad_mixed", 1.0)])
def test_closed_loop_with_the_native_fmus_equals_the_python_fmus_bit_for_bit(fmu, native_fmu, name, stop, tmp_path):
    """The scenario through the orchestrator twice: every component whose block has kernels on its
    native FMU, then on its Python FMU (the others on their Python FMU both times); results.csv
    (written with 17 significant digits) and every recorded array are identical.

    pend_loa over 3 s crosses the disturbance switch at 2.5 s; quad_mixed over 1 s has the three
    axes, Omega_r and the gyro noise in the loop.
    """
    import orchestrator
    from ftc_fmu.fmu.registry import has_kernels

    results = {}
    native_components = []
    for backend in ("native", "python"):
        system = orchestrator.load_scenario(SCENARIO_DIR / f"{name}.toml")
        system.metrics = {}  # their windows (last 5 s, after the fault) are empty in a shortened run
        for component, spec in system.components.items():
            native = backend == "native" and has_kernels(spec.fmu)
            if native:
                native_components.append(component)
            spec.fmu = str(native_fmu(spec.fmu) if native else fmu(spec.fmu))
        results[backend] = orchestrator.run_scenario(system, out=tmp_path / backend, stop=stop, plots=False)
    assert any(c.startswith("plant_") for c in native_components)
    assert any(c in ("aftc", "bsmc") for c in native_components)
    native_csv = (tmp_path / "native" / "results.csv").read_bytes()
    assert native_csv == (tmp_path / "python" / "results.csv").read_bytes()
    native, python = results["native"], results["python"]
    assert native.time.tobytes() == python.time.tobytes() and len(native.time) == round(stop / H) + 1
    assert native.completed and python.completed and native.signals == python.signals
    for signal in python.signals:
        assert native[signal].tobytes() == python[signal].tobytes(), signal
