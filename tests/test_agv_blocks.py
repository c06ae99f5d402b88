"""Unit tests of the AGV path-following blocks (spec ``agv_path_following.md``): vehicle, paths,
path reference, funnel mapping, steering and speed controllers. No FMI here."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest

from ftc_fmu.controllers.agv_funnel import funnel, map_error, sat, sig, unmap_error, xi_rate
from ftc_fmu.core.ops import FLOAT_OPS as OPS
from ftc_fmu.controllers.agv_path_controller import B_NOMINAL, AgvPathController
from ftc_fmu.controllers.agv_velocity_controller import MR_NOMINAL, AgvVelocityController
from ftc_fmu.core.errors import ParameterError
from ftc_fmu.plants.agv_vehicle import AgvVehicle, nominal_input_gain, nominal_lateral_coefficients
from ftc_fmu.sources.agv_path_reference import AgvPathReference, nearest_sample, wrap_angle
from ftc_fmu.sources.agv_paths import (dlc_lateral, dlc_path, scurve_minimum_speed, scurve_path,
                                       scurve_speed_plan)

H = 1e-3
KMH = 1.0 / 3.6
VEHICLE = dict(m=1412.0, iz=1536.7, lf=1.06, lr=1.85, cf=128916.0, cr=85944.0)


# ---------------------------------------------------------------------------------------------- vehicle
def derivatives(block: AgvVehicle, state, u: float = 0.0, torque: float = 0.0) -> np.ndarray:
    block.state = tuple(float(v) for v in state)
    block.set_inputs(steer_column_angle=u, wheel_torque_total=torque)
    block.update_outputs()
    return np.array(block._derivatives(OPS, block.state, block._steer(OPS, u), torque))


def test_vehicle_linearisation_is_the_papers_lateral_model_eq6():
    """With linear tyres and no torque, d(beta, gamma)/dt at straight running is eq. (6) exactly.

    Central differences of the block's derivative at vx = 12 m/s give a11, a12, a21, a22 (beta ~ vy/vx
    at constant vx) and b1 cs, b2 cs (per rad of column angle); step 1e-6 makes the O(step^2) error
    ~1e-10, far below the 1e-6 relative tolerance.
    """
    vx = 12.0
    plant = AgvVehicle(tyre_model=0)
    m, iz, lf, lr, cf, cr = (VEHICLE[k] for k in ("m", "iz", "lf", "lr", "cf", "cr"))
    a11 = -(cf + cr) / (m * vx)
    a12 = (cr * lr - cf * lf) / (m * vx**2) - 1.0
    a21 = (lr * cr - lf * cf) / iz
    a22 = -(lf**2 * cf + lr**2 * cr) / (iz * vx)
    b1, b2 = cf / (m * vx), lf * cf / iz
    eps = 1e-6

    def lateral(vy, gamma, u):
        d = derivatives(plant, (0.0, 0.0, 0.0, vx, vy, gamma), u)
        return d[4] / vx, d[5]  # beta_dot ~ vy_dot / vx, gamma_dot

    def partial(index, step):
        args = [0.0, 0.0, 0.0]
        args[index] = step
        plus = np.array(lateral(*args))
        args[index] = -step
        minus = np.array(lateral(*args))
        return (plus - minus) / (2.0 * step)

    d_beta = partial(0, eps * vx) * vx  # d/d beta = vx d/d vy
    d_gamma = partial(1, eps)
    d_u = partial(2, eps)
    np.testing.assert_allclose(d_beta, [a11, a21], rtol=1e-6)
    np.testing.assert_allclose(d_gamma, [a12, a22], rtol=1e-6)
    np.testing.assert_allclose(d_u, [b1 * 0.0625, b2 * 0.0625], rtol=1e-6)


def test_vehicle_tanh_tyre_keeps_the_cornering_slope_and_saturates_at_mu_fz():
    plant = AgvVehicle(mu=0.5)
    fz_front = 1412.0 * 9.81 * 1.85 / (1.06 + 1.85)
    small = plant._lateral_forces(OPS, 1e-5, 15.0, 0.0, 0.0)
    assert small[2] == pytest.approx(128916.0 * 1e-5, rel=1e-6)
    large = plant._lateral_forces(OPS, 0.6, 15.0, 0.0, 0.0)
    assert large[2] == pytest.approx(0.5 * fz_front, rel=1e-6)
    linear = AgvVehicle(tyre_model=0)._lateral_forces(OPS, 0.6, 15.0, 0.0, 0.0)
    assert linear[2] == pytest.approx(128916.0 * 0.6)


def test_vehicle_straight_run_under_constant_torque_is_exact():
    """No steering, constant torque: vx = vx0 + (T/(mR)) t and x = vx0 t + a t^2/2 (RK4 is exact on
    polynomials of this degree, so only rounding remains)."""
    plant = AgvVehicle(x0=1.0, y0=-2.0, psi0=0.0, vx0=10.0)
    plant.set_inputs(steer_column_angle=0.0, wheel_torque_total=1000.0)
    accel = 1000.0 / (1412.0 * 0.325)
    for k in range(2000):
        plant.step(k * H, H)
    out = plant.output_values()
    assert out["vx"] == pytest.approx(10.0 + 2.0 * accel, rel=1e-12)
    assert out["x"] == pytest.approx(1.0 + 20.0 + 0.5 * accel * 4.0, rel=1e-12)
    assert out["y"] == -2.0 and out["vy"] == 0.0 and out["yaw_rate"] == 0.0
    assert out["ax"] == pytest.approx(accel, rel=1e-12)


def test_vehicle_steering_is_clipped_and_feedthrough_outputs_read_the_inputs():
    plant = AgvVehicle(vx0=15.0)
    plant.set_inputs(steer_column_angle=20.0)
    out = plant.output_values()
    assert out["delta_f"] == 0.6
    plant.set_inputs(steer_column_angle=-1.0)
    out = plant.output_values()
    assert out["delta_f"] == -0.0625
    assert out["alpha_f"] == pytest.approx(-0.0625)
    assert out["ay"] == pytest.approx(out["fy_front"] * math.cos(-0.0625) / 1412.0)
    assert out["x"] == 0.0 and out["vx"] == 15.0  # state outputs are the initial state


def test_vehicle_steady_cornering_matches_the_understeer_gradient():
    """Linear tyres, small steer, speed held by torque: the yaw rate settles at
    gamma = vx delta / (l + K_us vx^2), K_us = m (lr/Cf - lf/Cr)/l (understeer gradient, §2.5)."""
    vx, delta = 15.0, 0.01
    plant = AgvVehicle(tyre_model=0, vx0=vx, x0=0.0, y0=0.0, psi0=0.0)
    for k in range(8000):
        plant.update_outputs()
        # hold vx with a proportional torque (time constant m R / 5000 = 0.09 s; drag error ~5e-4 m/s)
        plant.set_inputs(steer_column_angle=delta / 0.0625, wheel_torque_total=5000.0 * (vx - plant.vx))
        plant.step(k * H, H)
    l = 1.06 + 1.85
    k_us = 1412.0 * (1.85 / 128916.0 - 1.06 / 85944.0) / l
    assert k_us == pytest.approx(9.8e-4, rel=0.05)
    out = plant.output_values()
    assert out["vx"] == pytest.approx(vx, abs=1e-3)
    assert out["yaw_rate"] == pytest.approx(out["vx"] * delta / (l + k_us * out["vx"] ** 2), rel=2e-3)


def test_vehicle_state_copies_and_parameter_errors():
    plant = AgvVehicle()
    plant.set_inputs(steer_column_angle=0.5, wheel_torque_total=300.0)
    for k in range(100):
        plant.step(k * H, H)
    saved = plant.get_state()
    run1 = [plant.step((100 + k) * H, H) or plant.output_values()["y"] for k in range(50)]
    plant.set_state(saved)
    run2 = [plant.step((100 + k) * H, H) or plant.output_values()["y"] for k in range(50)]
    assert run1 == run2
    with pytest.raises(ParameterError, match="tyre_model"):
        AgvVehicle(tyre_model=2)
    with pytest.raises(ParameterError, match=r"AgvVehicle\.mu"):
        AgvVehicle(mu=-0.1)


def test_derived_constants_of_spec_2_5():
    """b = 14.599 1/s^2, mR = 458.9 kg m, nominal A at 35 and 50 km/h (spec §2.5, §7.1: to 1e-4 / table digits)."""
    b = nominal_input_gain(1412.0, 1536.7, 1.06, 128916.0, 0.0625, 1.6)
    assert abs(b - 14.599) < 1e-3 / 2 and B_NOMINAL == b
    assert abs(1.0 / b - 0.068499) < 1e-6
    assert abs(MR_NOMINAL - 458.9) < 1e-4
    for speed, table in ((35.0, (-15.651, 23.266, -0.833, -47.014)), (50.0, (-10.956, 23.266, -0.918, -32.910))):
        a = nominal_lateral_coefficients(*VEHICLE.values(), speed * KMH, 1.6)
        np.testing.assert_allclose(a, table, atol=6e-4)


# ---------------------------------------------------------------------------------------------- paths
def test_scurve_geometry_of_spec_3_1():
    path = scurve_path()
    arrays = path.as_arrays()
    i_half, i_end = int(round(250.0 / 0.05)), int(round(500.0 / 0.05))
    assert arrays["psi"][i_half] == pytest.approx(1.25, abs=1e-12)  # each bend turns kappa_max l / 2
    assert arrays["psi"][i_end] == pytest.approx(0.0, abs=1e-12)
    assert (arrays["x"][i_end], arrays["y"][i_end]) == (pytest.approx(364.3, abs=0.05), pytest.approx(262.8, abs=0.05))
    assert arrays["kappa"].max() == pytest.approx(0.01) and arrays["kappa"].min() == pytest.approx(-0.01)
    assert arrays["kappa"][int(round(125.0 / 0.05))] == pytest.approx(0.01)
    assert path.length == pytest.approx(1200.0)
    # the samples are self-consistent: unit spacing, heading = chord direction, kappa = dpsi/ds
    dx, dy = np.diff(arrays["x"]), np.diff(arrays["y"])
    np.testing.assert_allclose(np.hypot(dx, dy), 0.05, atol=1e-9)
    np.testing.assert_allclose(np.arctan2(dy, dx), 0.5 * (arrays["psi"][1:] + arrays["psi"][:-1]), atol=1e-6)
    np.testing.assert_allclose(np.diff(arrays["psi"]) / 0.05, 0.5 * (arrays["kappa"][1:] + arrays["kappa"][:-1]),
                               atol=1e-12)


def test_scurve_speed_plan_of_eq_53():
    """v_d,min = 11.024 m/s at s = l/2 and 3l/2 (spec §7.1 to 1e-4), back to 60 km/h at l and 2l;
    dv_d/dt = v_d dv_d/ds everywhere (central differences)."""
    v0 = 60.0 * KMH
    assert abs(scurve_minimum_speed(v0, 250.0, 0.02) - 11.024) < 1e-4
    for s in (125.0, 375.0):
        assert scurve_speed_plan(OPS, s, v0, 250.0, 0.02)[0] == pytest.approx(scurve_minimum_speed(v0, 250.0, 0.02))
    for s in (0.0, 250.0, 500.0, 800.0):
        assert scurve_speed_plan(OPS, s, v0, 250.0, 0.02) == (pytest.approx(v0), 0.0)
    rates = [scurve_speed_plan(OPS, s, v0, 250.0, 0.02)[1] for s in np.linspace(0, 500, 2001)]
    assert max(np.abs(rates)) == pytest.approx(1.25)  # 0.25 alpha_s l
    for s in np.linspace(1.0, 499.0, 97):
        v, rate = scurve_speed_plan(OPS, s, v0, 250.0, 0.02)
        slope = (scurve_speed_plan(OPS, s + 1e-4, v0, 250.0, 0.02)[0] - scurve_speed_plan(OPS, s - 1e-4, v0, 250.0, 0.02)[0]) / 2e-4
        assert rate == pytest.approx(v * slope, abs=1e-6)
    lateral = max(scurve_speed_plan(OPS, s, v0, 250.0, 0.02)[0] ** 2 * k
                  for s, k in zip(scurve_path().s, scurve_path().kappa) if s < 500.0)
    assert lateral == pytest.approx(1.22, abs=0.01)


def test_dlc_geometry_of_spec_3_2():
    path = dlc_path()
    arrays = path.as_arrays()
    assert path.length == pytest.approx(450.5, abs=0.05)
    assert np.abs(arrays["kappa"]).max() == pytest.approx(0.01237, abs=1e-5)
    assert (60.0 * KMH) ** 2 * np.abs(arrays["kappa"]).max() == pytest.approx(3.44, abs=0.01)
    assert arrays["y"].max() == pytest.approx(3.53, abs=0.005) and arrays["y"][-1] == pytest.approx(-1.65, abs=1e-6)
    np.testing.assert_allclose(np.hypot(np.diff(arrays["x"]), np.diff(arrays["y"])), 0.05, atol=1e-8)
    np.testing.assert_allclose(np.gradient(arrays["kappa"], 0.05)[1:-1], arrays["dkappa"][1:-1], atol=1e-7)
    # the analytic derivatives of Y(X) agree with differences
    x = np.linspace(0.0, 200.0, 4001)
    y, y1, y2, y3 = dlc_lateral(x, 4.05, 5.7, 37.5, 32.925, 40.785, 84.69)
    np.testing.assert_allclose(np.gradient(y, x)[1:-1], y1[1:-1], atol=2e-5)
    np.testing.assert_allclose(np.gradient(y2, x)[1:-1], y3[1:-1], atol=2e-6)


def test_path_tables_are_shared_by_deepcopy_and_rebuilt_by_pickle():
    path = scurve_path()
    assert copy.deepcopy(path) is path
    restored = pickle.loads(pickle.dumps(path))
    assert restored is path  # rebuilt through the cached builder
    other = pickle.loads(pickle.dumps(dlc_path(stretch=1.2)))
    assert other.x == dlc_path(stretch=1.2).x


# ---------------------------------------------------------------------------------------------- path reference
def reference_outputs(block: AgvPathReference, x, y, psi=0.0, vx=10.0):
    block.set_inputs(x=x, y=y, psi=psi, vx=vx)
    return block.output_values()


@pytest.mark.parametrize("maneuver", [0, 1])
def test_projection_recovers_arc_length_and_offset(maneuver):
    """Points offset by d along the left normal at arc length s project back to (s, d): to 1e-9 at
    samples. Between samples the refinement along the sample's tangent (spec §3) errs in s by up to
    |d| kappa |s - s_i| <= |d| 0.0125 ds/2 (the tangent turns by kappa (s - s_i) over the gap) and in
    e_d by O(kappa ds^2) ~ 1e-6 m."""
    block = AgvPathReference(maneuver=maneuver)
    path = block.path
    rng = np.random.default_rng(1)
    for i in sorted(rng.integers(0, 8000, 40)):
        d = rng.uniform(-3.0, 3.0)
        for frac, tol, tol_s in ((0.0, 1e-9, 1e-9), (0.37, 1e-5, abs(d) * 0.0125 * 0.025 + 1e-6)):
            s = path.s[i] + frac * path.ds
            psi = path.psi[i] + frac * (path.psi[i + 1] - path.psi[i])
            px = path.x[i] + frac * (path.x[i + 1] - path.x[i])
            py = path.y[i] + frac * (path.y[i + 1] - path.y[i])
            block.last_index = max(i - 100, 0)
            out = reference_outputs(block, px - d * math.sin(psi), py + d * math.cos(psi), psi + 0.1, 12.0)
            assert out["s_path"] == pytest.approx(s, abs=tol_s)
            assert out["e_d"] == pytest.approx(d, abs=tol)
            assert out["e_psi"] == pytest.approx(0.1, abs=tol + 0.0125 * tol_s)
            assert out["v_s"] == pytest.approx(12.0 / (1.0 - out["e_d"] * out["kappa"]))
            assert math.hypot(out["x_ref"] - px, out["y_ref"] - py) < tol_s + 1e-5


def test_descent_search_equals_the_windowed_nearest_sample():
    """Spec §3: nearest sample in the window -20 m / +40 m around the previous one."""
    path = scurve_path()
    xs, ys = np.asarray(path.x), np.asarray(path.y)
    rng = np.random.default_rng(7)
    block = AgvPathReference()
    for _ in range(300):
        i = int(rng.integers(0, path.count - 1))
        start = int(np.clip(i + rng.integers(-300, 600), 0, path.count - 1))
        px, py = xs[i] + rng.normal(0.0, 3.0), ys[i] + rng.normal(0.0, 3.0)
        lo, hi = max(start - 400, 0), min(start + 800, path.count - 1)
        window = np.arange(lo, hi + 1)
        expected = window[np.argmin((xs[window] - px) ** 2 + (ys[window] - py) ** 2)]
        assert nearest_sample(OPS, path, px, py, start, 400, 800) == expected
        block.last_index, block.x, block.y = start, px, py
        block.advance(0.0, 1e-3)  # the kernel's generated Python
        assert block.last_index == expected


def test_path_reference_state_and_speed_plan():
    block = AgvPathReference()
    x0, y0, psi0 = block.start_pose(3.0, -0.03)
    out = reference_outputs(block, x0, y0, psi0, 35.0 * KMH)
    assert out["s_path"] == pytest.approx(0.0, abs=1e-12)
    assert out["e_d"] == pytest.approx(3.0, abs=1e-12) and out["e_psi"] == pytest.approx(-0.03, abs=1e-12)
    assert out["v_d"] == pytest.approx(60.0 * KMH)
    # the projection index follows the vehicle only through advance(), at most 40 m per step
    i = int(round(125.0 / 0.05))
    reference_outputs(block, block.path.x[i], block.path.y[i])
    assert block.last_index == 0
    block.step(0.0, H)
    assert block.last_index == 800
    for k in range(1, 4):
        block.step(k * H, H)
    assert block.last_index == i
    assert reference_outputs(block, block.path.x[i], block.path.y[i])["s_path"] == pytest.approx(125.0, abs=1e-9)
    assert reference_outputs(block, block.path.x[i], block.path.y[i])["v_d"] == pytest.approx(11.024, abs=1e-4)
    assert wrap_angle(3.5 * math.pi) == pytest.approx(-0.5 * math.pi)
    with pytest.raises(ParameterError, match="v_d\\^2"):
        AgvPathReference(v_d0=5.0)


# ---------------------------------------------------------------------------------------------- funnel
FUNNELS = {  # spec §5.1: (alpha_lo, alpha_up, r1, r2, rho_inf), rho(0), bounds at 0, later bounds
    "scurve_p": ((3, 4, 0.05, 0.6, 0.01), 0.87203, (-2.6161, 3.4881),
                 {2: (-1.994, 2.658), 5: (-1.371, 1.828), 10: (-0.778, 1.037), 20: (-0.285, 0.380),
                  30: (-0.121, 0.162), 40: (-0.063, 0.084), 60: (-0.034, 0.046)}),
    "scurve_v": ((10, 20, 0.1, 0.4, 0.05), 1.68193, (-16.819, 33.639),
                 {2: (-9.12, 18.24), 5: (-4.46, 8.92), 10: (-1.79, 3.59), 20: (-0.67, 1.33)}),
    "dlc_p": ((2, 1, 0.07, 0.6, 0.01), 0.87203, (-1.7441, 0.8720),
              {2: (-1.199, 0.599), 5: (-0.723, 0.362), 10: (-0.341, 0.170), 20: (-0.095, 0.047),
               30: (-0.038, 0.019)}),
    "dlc_v": ((10, 20, 0.7, 0.4, 0.01), 1.64193, (-16.419, 32.839),
              {2: (-0.662, 1.324), 5: (-0.108, 0.216), 10: (-0.100, 0.200)}),
}


@pytest.mark.parametrize("name", FUNNELS)
def test_funnel_constants_of_spec_5_1(name):
    """rho(0) and the t = 0 bounds to 1e-4 (spec §7.3 criterion 6, the table's rounding: half a unit
    of its last digit), later bounds to the table's digits, the limit alpha rho_inf."""
    (alo, aup, r1, r2, rho_inf), rho0, bounds0, later = FUNNELS[name]
    rho = funnel(OPS, 0.0, r1, r2, rho_inf)[0]
    assert abs(rho - rho0) < 1e-4 / 2 + 1e-12
    digits = 1e-4 if abs(bounds0[0]) < 10 else 1e-3
    assert abs(-alo * rho - bounds0[0]) <= digits / 2 + 1e-12 and abs(aup * rho - bounds0[1]) <= digits / 2 + 1e-12
    for t, (lo, hi) in later.items():
        rho_t = funnel(OPS, float(t), r1, r2, rho_inf)[0]
        step = 1e-3 if name.endswith("_p") or name == "dlc_v" else 1e-2
        assert abs(-alo * rho_t - lo) <= step / 2 + 1e-9 and abs(aup * rho_t - hi) <= step / 2 + 1e-9, t
    assert funnel(OPS, 1e5, r1, r2, rho_inf) == (rho_inf, 0.0, 0.0)


def test_funnel_derivatives_and_mapping():
    r1, r2, rho_inf, alo, aup = 0.05, 0.6, 0.01, 3.0, 4.0
    for t in (0.0, 3.0, 20.0):
        rho, rho_dot, rho_ddot = funnel(OPS, t, r1, r2, rho_inf)
        d = 1e-5
        assert rho_dot == pytest.approx((funnel(OPS, t + d, r1, r2, rho_inf)[0] - funnel(OPS, t - d, r1, r2, rho_inf)[0]) / (2 * d),
                                        rel=1e-7)
        assert rho_ddot == pytest.approx((funnel(OPS, t + d, r1, r2, rho_inf)[1] - funnel(OPS, t - d, r1, r2, rho_inf)[1]) / (2 * d),
                                         rel=1e-6)
    assert map_error(OPS, 0.0, 0.5, alo, aup).z == pytest.approx(0.0, abs=1e-15)
    for e in np.linspace(-1.4, 1.9, 23):
        mapped = map_error(OPS, e, 0.5, alo, aup)
        assert not mapped.outside and mapped.xi > 0.0
        assert unmap_error(OPS, mapped.z, 0.5, alo, aup) == pytest.approx(e, abs=1e-12)
    assert map_error(OPS, 2.0, 0.5, alo, aup).outside and map_error(OPS, -1.5, 0.5, alo, aup).outside
    assert math.isfinite(map_error(OPS, 50.0, 0.5, alo, aup).z)  # guarded
    # dz/dt and dxi/dt along e(t) = 0.3 + 0.2 t inside a moving funnel, against central differences
    def at(t):
        rho, rho_dot, _ = funnel(OPS, t, r1, r2, rho_inf)
        e = 0.3 + 0.2 * t
        mapped = map_error(OPS, e, rho, alo, aup)
        return mapped, xi_rate(OPS, mapped.y, 0.2, e, rho, rho_dot, alo, aup)
    d = 1e-5
    mapped, (z_dot, xi_dot) = at(2.0)
    assert z_dot == pytest.approx((at(2.0 + d)[0].z - at(2.0 - d)[0].z) / (2 * d), rel=1e-7)
    assert xi_dot == pytest.approx((at(2.0 + d)[0].xi - at(2.0 - d)[0].xi) / (2 * d), rel=1e-6)
    assert sig(OPS, -8.0, 1.0 / 3.0) == pytest.approx(-2.0) and sig(OPS, 0.0, 1.0 / 3.0) == 0.0
    assert (sat(OPS, 3.0), sat(OPS, -3.0), sat(OPS, 0.25)) == (1.0, -1.0, 0.25)


# ---------------------------------------------------------------------------------------------- steering controller
def steering_at(block: AgvPathController, t: float, **inputs) -> AgvPathController:
    block.time = t
    block.set_inputs(**inputs)
    block.update_outputs()
    return block


@pytest.mark.parametrize("mode", [0, 2])
def test_xi2_is_the_time_derivative_of_h_when_the_preview_acceleration_is_zero(mode):
    """h = e_p' - e_p rho'/rho + k1 z^3/xi (funnel) or e_p' + k1c e_p^3 (CBC); h' = e_p'' + xi2, so along
    e_p(t) = e0 + v t (e_p'' = 0) the law's xi2 must equal dh/dt (central differences, step 1e-5 s)."""
    block = AgvPathController(mode=mode)
    e0, v = 0.8, -0.15

    def h_at(t):
        return steering_at(block, t, e_d=e0 + v * t, e_psi=0.0, vy=v, vx=10.0, kappa=0.0, yaw_rate=0.0).h

    d = 1e-5
    for t in (0.5, 4.0, 8.0):  # e_p stays inside the S-curve funnel
        h_at(t)
        xi2 = block.terms().xi2
        assert xi2 == pytest.approx((h_at(t + d) - h_at(t - d)) / (2 * d), rel=1e-6, abs=1e-9)


def test_full_ge_is_the_preview_acceleration_of_the_linear_single_track_model():
    """Spec §2.4: e_p'' = g_e + A^T X + b u for the linear single-track model, with the corrected g_e.

    The vehicle (linear tyres) drives the S-curve around s = 100 m with a fixed road-wheel angle of
    0.02 rad; e_p'' is taken by central differences (over 20 ms) of e_p'(t) from the path reference.
    The residual of the full g_e comes from the small-angle approximations of (8)-(10) and measures
    about 0.2 % of |vx gamma| (the term the printed g_e omits); the bound is 1 %. The printed form
    misses by about |vx gamma| (bound: more than 90 % of it).
    """
    path = AgvPathReference()
    s0 = int(round(100.0 / 0.05))
    psi_s = path.path.psi[s0]
    vx = 14.0
    plant = AgvVehicle(tyre_model=0, vx0=vx, x0=path.path.x[s0] - 0.5 * math.sin(psi_s),
                       y0=path.path.y[s0] + 0.5 * math.cos(psi_s), psi0=psi_s + 0.01)
    path.last_index = s0
    u = 0.02 / 0.0625  # a mild left steer: delta_f = 0.02 rad
    controller = {form: AgvPathController(ge_form=form) for form in (0, 1)}
    traces = []
    for k in range(1400):
        plant.set_inputs(steer_column_angle=u, wheel_torque_total=0.0)
        car = plant.output_values()
        ref = reference_outputs(path, car["x"], car["y"], car["psi"], car["vx"])
        values = dict(e_d=ref["e_d"], e_psi=ref["e_psi"], kappa=ref["kappa"], dkappa_ds=ref["dkappa_ds"],
                      v_s=ref["v_s"], vx=car["vx"], vy=car["vy"], yaw_rate=car["yaw_rate"])
        row = {}
        for form, block in controller.items():
            block.set_inputs(**values)
            block.ax_held = car["ax"]
            terms = block.terms()
            row[form] = terms.g_e
            row["e_p_dot"] = terms.e_p_dot
        a = nominal_lateral_coefficients(*VEHICLE.values(), car["vx"], 1.6)
        x = (car["vx"] * car["beta"], car["beta"], car["vx"] * car["yaw_rate"], car["yaw_rate"])
        row["rest"] = sum(ai * xi for ai, xi in zip(a, x)) + B_NOMINAL * u
        row["vx_gamma"] = car["vx"] * car["yaw_rate"]
        traces.append(row)
        path.step(k * H, H)
        plant.step(k * H, H)
    e_p_dot = np.array([r["e_p_dot"] for r in traces])
    lag = 10  # central differences over 20 ms average out the projection's sample switching
    e_p_ddot = (e_p_dot[2 * lag:] - e_p_dot[:-2 * lag]) / (2 * lag * H)
    mid = traces[lag:-lag]
    window = slice(800, None)  # after the steering transient
    vx_gamma = np.array([r["vx_gamma"] for r in mid])[window]
    full = np.array([r[0] + r["rest"] for r in mid])[window]
    printed = np.array([r[1] + r["rest"] for r in mid])[window]
    assert np.abs(vx_gamma).min() > 1.0
    assert np.max(np.abs(e_p_ddot[window] - full) / np.abs(vx_gamma)) < 0.01
    assert np.min(np.abs(e_p_ddot[window] - printed) / np.abs(vx_gamma)) > 0.9


def test_steering_command_law_and_euler_adaptation_step():
    """One evaluation and one advance of PPC-FTC, written out from spec §5.2 independently."""
    block = AgvPathController()
    inputs = dict(e_d=0.4, e_psi=-0.02, kappa=0.004, dkappa_ds=-8e-5, v_s=12.1, vx=12.0, vy=0.1,
                  yaw_rate=0.05, ax=0.7)
    t = 2.5
    steering_at(block, t, **inputs)
    block.ax_held = 0.3
    block.b_hat_state, block.d_m_state, block.lambda3_state = 0.07, 0.4, 1.8
    block.a_hat = [-14.0, 22.0, -0.9, -45.0]
    L, k1, k2, k3 = 1.6, 0.5, 2.0, 2.0
    a = math.sinh(0.05 * t + 0.6)
    rho = math.cosh(0.05 * t + 0.6) / a - 1 + 0.01
    rho_dot = -0.05 / a**2
    rho_ddot = 2 * 0.05**2 * math.cosh(0.05 * t + 0.6) / a**3
    beta = math.atan2(0.1, 12.0)
    e_p = 0.4 + L * -0.02
    e_p_dot = 12.0 * math.sin(-0.02) + 0.1 * math.cos(-0.02) + L * (0.05 - 0.004 * 12.1)
    y = e_p / rho
    z = 0.5 * math.log(4 * (y + 3) / (3 * (4 - y)))
    G = 1 / (y + 3) + 1 / (4 - y)
    xi = G / (2 * rho)
    y_dot = (e_p_dot - e_p * rho_dot / rho) / rho
    z_dot = xi * (e_p_dot - e_p * rho_dot / rho)
    xi_dot = -rho_dot / (2 * rho**2) * G + (-1 / (y + 3) ** 2 + 1 / (4 - y) ** 2) * y_dot / (2 * rho)
    h = e_p_dot - e_p * rho_dot / rho + k1 * z**3 / xi
    xi2 = -(e_p_dot * rho_dot * rho + e_p * rho_ddot * rho - e_p * rho_dot**2) / rho**2 + k1 * (
        3 * z**2 * z_dot / xi - z**3 * xi_dot / xi**2)
    g_e = 0.3 * (-0.02 + beta - L * 0.004) + 12.0 * 0.05 - 0.004 * 12.0 * 12.1 - L * -8e-5 * 12.1 * 12.0
    X = (12.0 * beta, beta, 12.0 * 0.05, 0.05)
    u1 = z * xi + g_e + xi2 + sum(ai * x for ai, x in zip(block.a_hat, X)) + k2 * h**3 + k3 * math.copysign(abs(h) ** (1 / 3), h)
    sigma = max(-1.0, min(1.0, h / 0.05))
    lambda1 = abs(u1 + 0.4 * sigma) + 0.1
    eta = (1.8 - 1) * lambda1
    u2 = (0.4 + eta) * sigma
    block.update_outputs()
    assert block.steer_column_cmd == pytest.approx(-0.07 * (u1 + u2), rel=1e-12)
    assert block.h == pytest.approx(h, rel=1e-12) and block.z_p == pytest.approx(z, rel=1e-12)
    assert block.e_p == pytest.approx(e_p) and block.e_p_dot == pytest.approx(e_p_dot, rel=1e-12)
    assert block.bound_lo_p == pytest.approx(-3 * rho) and block.bound_up_p == pytest.approx(4 * rho)
    block.step(t, H)
    assert block.b_hat_state == pytest.approx(0.07 + H * (1.0 * 0.07**3 * h * (u1 + u2) + 1e-7 / 0.07), rel=1e-12)
    assert block.d_m_state == pytest.approx(0.4 + H * (abs(h) - 1e-2 * 0.4**3), rel=1e-12)
    assert block.lambda3_state == pytest.approx(1.8 + H * (0.5 * lambda1 * abs(h) - 1e-3 * 1.8**3), rel=1e-12)
    a_expected = [ai + H * (2.0 * x * h - 1e-4 * ai**3) for ai, x in zip([-14.0, 22.0, -0.9, -45.0], X)]
    np.testing.assert_allclose(block.a_hat, a_expected, rtol=1e-12)
    assert block.ax_held == 0.7  # the held acceleration is the input of this step, used at the next one


def test_steering_modes_robust_term_ax_hold_projection_and_latch():
    inputs = dict(e_d=0.5, e_psi=0.0, kappa=0.0, dkappa_ds=0.0, v_s=10.0, vx=10.0, vy=0.0, yaw_rate=0.0)
    commands = {}
    for mode in range(4):
        block = AgvPathController(mode=mode)
        steering_at(block, 1.0, **inputs)
        commands[mode] = block.steer_column_cmd
        terms = block.terms()
        assert (terms.eta > 0.0) == (mode in (0, 2))
        assert block.lambda3_hat == (1.5 if mode in (0, 2) else 1.0)
        if mode in (2, 3):
            assert block.z_p == block.e_p  # CBC: z_p := e_p, xi := 1
        before = block.steer_column_cmd
        block.set_input("ax", 5.0)
        block.update_outputs()
        assert block.steer_column_cmd == before  # ax is used one step late
        for k in range(3):
            block.step(1.0 + k * H, H)
        assert (block.lambda3_state == 1.0) == (mode in (1, 3))
    assert len(set(commands.values())) == 4
    assert abs(commands[0]) > abs(commands[1])  # the FTC term adds authority
    block = AgvPathController(p_b=1e6)
    steering_at(block, 0.0, **{**inputs, "e_d": 2.5})
    for k in range(200):
        block.step(k * H, H)
        block.update_outputs()
        assert block.b_hat_min <= block.b_hat <= block.b_hat_max
    assert abs(block.steer_column_cmd) <= 9.6
    block = AgvPathController()
    steering_at(block, 0.0, **{**inputs, "e_d": 3.0})  # below alpha_up rho(0) = 3.488 m
    assert not block.ppc_violation
    steering_at(block, 0.0, **{**inputs, "e_d": 3.6})
    assert block.ppc_violation
    block.step(0.0, H)
    steering_at(block, H, **{**inputs, "e_d": 0.0})
    assert block.ppc_violation  # latched
    with pytest.raises(ParameterError, match="b_hat0"):
        AgvPathController(b_hat0=1.0)
    with pytest.raises(ParameterError, match="mode"):
        AgvPathController(mode=4)


# ---------------------------------------------------------------------------------------------- speed controller
def test_speed_controller_law_and_adaptation():
    block = AgvVelocityController()
    block.set_inputs(vx=35.0 * KMH, v_d=60.0 * KMH, e_d=3.0, kappa=0.0)
    out = block.output_values()
    assert out["e_v"] == pytest.approx(-25.0 * KMH)
    assert out["wheel_torque_cmd"] == 2000.0 and out["torque_saturated"]  # T_a starts at its limit (§7.2)
    assert out["rho_v"] == pytest.approx(1.68193, abs=1e-5)
    t = 3.0
    block.time = t
    block.bv_state, block.d_vm_state, block.lambda_v3_state = 500.0, 0.3, 1.4
    block.set_inputs(vx=15.5, v_d=15.2, e_d=0.5, kappa=0.002)
    e_v = 15.5 - 15.2 * (1 - 0.5 * 0.002)
    a = math.sinh(0.1 * t + 0.4)
    rho = math.cosh(0.1 * t + 0.4) / a - 1 + 0.05
    rho_dot = -0.1 / a**2
    y = e_v / rho
    z = 0.5 * math.log(20 * (y + 10) / (10 * (20 - y)))
    xi = (1 / (y + 10) + 1 / (20 - y)) / (2 * rho)
    t1 = 0.5 * z**3 / xi + 0.5 * math.copysign(abs(z) ** (1 / 3), z) / xi - e_v * rho_dot / rho
    sigma = max(-1.0, min(1.0, z * xi / 0.05))
    lam1 = abs(t1 + 0.3 * sigma) + 0.05
    t2 = (0.3 + 0.4 * lam1) * sigma
    out = block.output_values()
    assert out["wheel_torque_cmd"] == pytest.approx(-500.0 * (t1 + t2), rel=1e-12)
    assert out["e_v"] > 0 and out["wheel_torque_cmd"] < 0  # too fast: brake
    block.step(t, H)
    assert block.bv_state == pytest.approx(500 + H * (2e-6 * 500**3 * z * xi * (t1 + t2) + 1e-3 / 500), rel=1e-12)
    assert block.d_vm_state == pytest.approx(0.3 + H * (0.5 * abs(z * xi) - 1e-2 * 0.3**3), rel=1e-12)
    assert block.lambda_v3_state == pytest.approx(1.4 + H * (0.2 * lam1 * abs(z * xi) - 1e-3 * 1.4**3), rel=1e-12)
    with pytest.raises(ParameterError, match="bv_hat0"):
        AgvVelocityController(bv_hat0=1e4)
