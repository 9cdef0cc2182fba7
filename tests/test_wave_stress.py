"""The stress of a plane wave (triggering.experiment.waveform:
plane_wave_stress, dynamic_shear_stress, ...), checked against a plane wave
sampled on a grid, whose strain is taken by finite differences in x; every
error names its key.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from triggering.experiment.waveform import (WaveformError, dynamic_normal_stress, dynamic_shear_stress,
                                            peak_ground_velocity, plane_wave_stress)

G = 3.0e4          # MPa: 30 GPa
C_S = 3.5e3        # m/s


# --- the plane-wave stress --------------------------------------------------

def _plane_wave(c, x0=2.0e4):
    """u(x, t) = f(x - c t), f a Gaussian-windowed 1 Hz wavelet; the
    particle velocity at x0 and the strain du/dx there, both by central
    differences on a fine grid (not from the formula under test)."""
    wavelength = c / 1.0

    def f(s):                                                           # m
        return 1e-3 * np.exp(-0.5 * (s / wavelength) ** 2) * np.cos(2 * math.pi * s / wavelength)

    t = np.linspace(0.0, 2 * x0 / c, 4001)
    h_t, h_x = 1e-4, 1e-2
    v = (f(x0 - c * (t + h_t)) - f(x0 - c * (t - h_t))) / (2 * h_t)
    strain = (f(x0 + h_x - c * t) - f(x0 - h_x - c * t)) / (2 * h_x)
    return v, strain


def test_shear_stress_is_the_modulus_times_the_strain_of_a_plane_s_wave():
    v, strain = _plane_wave(C_S)
    tau = dynamic_shear_stress(v, G, C_S)
    # tau = G du_y/dx up to the sign of a wave travelling towards +x
    # (measured 7e-8: the truncation of the differences)
    assert np.max(np.abs(tau + G * strain)) < 1e-6 * np.max(np.abs(G * strain))
    assert np.array_equal(plane_wave_stress(v, "shear", G, shear_wave_speed=C_S), tau)


def test_normal_stress_is_the_p_wave_modulus_times_the_strain():
    c_p = 6.0e3
    v, strain = _plane_wave(c_p)
    for lam in (None, 2.0e4, -1.0e4):
        m_p = (G if lam is None else lam) + 2 * G
        sigma = dynamic_normal_stress(v, G, c_p, lame_lambda=lam)
        assert np.max(np.abs(sigma + m_p * strain)) < 1e-6 * np.max(np.abs(m_p * strain))
        assert np.array_equal(plane_wave_stress(v, "normal", G, p_wave_speed=c_p, lame_lambda=lam), sigma)


def test_stress_in_numbers():
    # 1 cm/s: 30 GPa x 0.01 / 3500 = 0.0857 MPa, about 1 bar; a Poisson solid with c_p = sqrt(3) c_s
    # has one density, so sigma / tau = rho c_p v / rho c_s v = sqrt(3)
    assert math.isclose(float(plane_wave_stress(0.01, "shear", G, shear_wave_speed=C_S)), 0.0857142857, rel_tol=1e-9)
    assert math.isclose(float(plane_wave_stress(0.01, "normal", G, p_wave_speed=6.0e3)), 0.15, rel_tol=1e-12)
    tau = dynamic_shear_stress(0.01, G, C_S)
    assert math.isclose(float(dynamic_normal_stress(0.01, G, math.sqrt(3) * C_S) / tau), math.sqrt(3), rel_tol=1e-12)
    # rho c_s v with rho = 2700 kg/m^3, c_s = 3464 m/s: G = rho c_s^2 = 32.4 GPa
    rho, c = 2700.0, 3464.0
    assert math.isclose(float(dynamic_shear_stress(0.01, rho * c ** 2 * 1e-6, c)), rho * c * 0.01 * 1e-6, rel_tol=1e-12)
    v = np.array([0.0, -0.02, 0.01])
    assert peak_ground_velocity(v) == 0.02 and np.allclose(dynamic_shear_stress(v, G, C_S), v * G / C_S, rtol=1e-15, atol=0)


def _key(call, *args, **kw):
    with pytest.raises(WaveformError) as e:
        call(*args, **kw)
    return e.value.key, str(e.value)


def test_missing_wave_speed_names_its_key():
    key, msg = _key(plane_wave_stress, np.ones(3), "shear", G, p_wave_speed=6.0e3)
    assert key == "shear_wave_speed" and "c_s" in msg
    key, msg = _key(plane_wave_stress, np.ones(3), "normal", G, shear_wave_speed=C_S)
    assert key == "p_wave_speed" and "c_p" in msg


@pytest.mark.parametrize("kw, key", [
    (dict(component="tensile", shear_wave_speed=C_S), "component"),
    (dict(component="Shear", shear_wave_speed=C_S), "component"),
    (dict(component="shear", shear_modulus=0.0, shear_wave_speed=C_S), "shear_modulus"),
    (dict(component="normal", shear_modulus=-1.0, p_wave_speed=6e3), "shear_modulus"),
    (dict(component="shear", shear_wave_speed=0.0), "shear_wave_speed"),
    (dict(component="shear", shear_wave_speed=float("nan")), "shear_wave_speed"),
    (dict(component="shear", shear_wave_speed="fast"), "shear_wave_speed"),
    (dict(component="normal", p_wave_speed=-6e3), "p_wave_speed"),
    (dict(component="normal", p_wave_speed=6e3, lame_lambda=-2.0e4), "lame_lambda"),   # = -2G/3
    (dict(component="normal", p_wave_speed=6e3, lame_lambda=float("inf")), "lame_lambda"),
])
def test_bad_stress_parameters_name_their_key(kw, key):
    kw = dict(dict(shear_modulus=G), **kw)
    assert _key(plane_wave_stress, np.ones(3), **kw)[0] == key


def test_non_finite_velocity_refused():
    with pytest.raises(ValueError, match="non-finite"):
        plane_wave_stress(np.array([0.0, np.nan]), "shear", G, shear_wave_speed=C_S)
