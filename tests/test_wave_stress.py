"""Ground velocity of real records and the stress of a plane wave
(triggering.experiment.waveform: read_velocity, plane_wave_stress, ...).

read_velocity is checked against ObsPy's own processing of the shipped
records, done here independently (response removal to 'VEL', or the
trapezoid integration of the K-NET acceleration, then ObsPy's band-pass),
and against wave packets and sines of known velocity written as MiniSEED in
each unit; the plane-wave stress against a plane wave sampled on a grid,
whose strain is taken by finite differences in x; every error names its
key.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from triggering.experiment.waveform import (TAPER_FRACTION, WaveformError, dynamic_normal_stress,
                                            dynamic_shear_stress, peak_ground_velocity, plane_wave_stress,
                                            read_intensity, read_velocity)

DATA = Path(__file__).resolve().parents[1] / "data"
KNET = DATA / "BO.AKT013..EW.1996-08-11.knet"
ULN = DATA / "IU.ULN.00.LH1.2015-07-18.mseed"
ULN_XML = DATA / "IU.ULN.00.LH1.xml"

G = 3.0e4          # MPa: 30 GPa
C_S = 3.5e3        # m/s
FS, DURATION = 100.0, 60.0
T = np.arange(int(FS * DURATION)) / FS


def _obspy_bandpass(tr, band):
    if band is not None:
        tr.filter("bandpass", freqmin=band[0], freqmax=band[1], corners=4, zerophase=True)
    return tr


def _obspy_uln(band):
    """IU.ULN LH1 to velocity as ObsPy documents remove_response: linear
    detrend, then remove_response (its own demean and 5 % cosine taper) to
    'VEL' with a pre-filter and a 60 dB water level.  The pre-filter has the
    corners read_velocity documents, (2/T, 4/T, 0.6 f_N, 0.8 f_N): without a
    band-pass the PGV depends on them (ObsPy's with low corners of 1 or
    5 mHz instead of 0.19 mHz: 8.3 % and 6.6 % more), with the band-pass it
    does not (1e-5)."""
    import obspy

    tr = obspy.read(str(ULN))[0]
    T_rec, f_n = tr.stats.npts / tr.stats.sampling_rate, 0.5 * tr.stats.sampling_rate
    tr.detrend("linear")
    tr.remove_response(inventory=obspy.read_inventory(str(ULN_XML)), output="VEL",
                       pre_filt=(2 / T_rec, 4 / T_rec, 0.6 * f_n, 0.8 * f_n), water_level=60)
    return _obspy_bandpass(tr, band)


def _obspy_knet(band):
    """K-NET AKT013 E-W acceleration (data x calib, m/s^2) to velocity by
    the usual strong-motion route: demean, linear detrend, 5 % cosine taper,
    trapezoid integration (Trace.integrate), linear detrend of the velocity
    (baseline), then the band-pass."""
    import obspy

    tr = obspy.read(str(KNET))[0]
    tr.data = tr.data * tr.stats.calib
    tr.detrend("demean")
    tr.detrend("linear")
    tr.taper(0.05, type="cosine")
    tr.integrate()
    tr.detrend("linear")
    return _obspy_bandpass(tr, band)


# --- the shipped records against ObsPy -------------------------------------

# (record, band-pass, tolerance on the PGV).  Measured differences of
# read_velocity's PGV from ObsPy's: ULN +0.079 % unfiltered, < 1e-6
# band-passed 0.01-0.1 Hz; K-NET +1.08 % unfiltered (the trapezoid's gain
# and the baseline: the long periods an unfiltered integration leaves
# open), +0.027 % band-passed 0.1-10 Hz
CASES = [("ULN", None, 0.005), ("ULN", (0.01, 0.1), 0.005),
         ("KNET", None, 0.02), ("KNET", (0.1, 10.0), 0.005)]


def _read(record, band):
    if record == "ULN":
        return read_velocity(ULN, response=ULN_XML, bandpass=band), _obspy_uln(band)
    return read_velocity(KNET, bandpass=band), _obspy_knet(band)


@pytest.mark.parametrize("record, band, tol", CASES)
def test_pgv_and_peak_dynamic_stress_agree_with_obspy(record, band, tol):
    v, ref = _read(record, band)
    assert v.t.size == ref.stats.npts and v.sampling_rate == ref.stats.sampling_rate
    pgv, pgv_ref = peak_ground_velocity(v.velocity), float(np.max(np.abs(ref.data)))
    assert abs(pgv / pgv_ref - 1) < tol
    # the same arrival: the peaks within a sample of each other
    assert abs(v.t[np.argmax(np.abs(v.velocity))] - ref.times()[np.argmax(np.abs(ref.data))]) <= 1 / v.sampling_rate
    # G PGV / c_s, G = 30 GPa, c_s = 3.5 km/s: the peak dynamic stress in MPa
    tau = plane_wave_stress(v.velocity, "shear", G, shear_wave_speed=C_S)
    assert abs(float(np.max(np.abs(tau))) / (G * pgv_ref / C_S) - 1) < tol


def test_peak_dynamic_stresses_of_the_records_are_plausible():
    # ULN: teleseismic M 7.0 at 78 degrees, PGV 2.4e-5 to 2.5e-5 m/s, so
    # 0.2 kPa; K-NET: M 5.9 at 81 km, PGV 7 mm/s, 0.06 MPa.  Checked as
    # orders of magnitude only: the numbers are ObsPy's PGVs
    for record, band, lo, hi in [("ULN", (0.01, 0.1), 1e-4, 1e-3), ("KNET", (0.1, 10.0), 1e-2, 1e-1)]:
        v, ref = _read(record, band)
        tau_peak = G * float(np.max(np.abs(ref.data))) / C_S
        assert lo < tau_peak < hi
        assert lo < float(np.max(np.abs(plane_wave_stress(v.velocity, "shear", G, C_S)))) < hi


@pytest.mark.parametrize("record, band, tol", [("ULN", (0.01, 0.1), 1e-4), ("KNET", (0.1, 10.0), 0.01)])
def test_band_passed_velocity_follows_obspy_sample_by_sample(record, band, tol):
    # away from the ends (taper, then 1/fmin): measured worst |v - v_obspy|
    # over PGV 2.6e-6 (ULN), 4.3e-3 (K-NET: spectral against trapezoid
    # integration, whose gain is 0.97 at 10 Hz)
    v, ref = _read(record, band)
    edge = TAPER_FRACTION * v.t[-1] + 1 / band[0]
    m = (v.t > edge) & (v.t < v.t[-1] - edge)
    assert np.max(np.abs(v.velocity[m] - ref.data[m])) / np.max(np.abs(ref.data)) < tol


def test_record_identity_and_note():
    v = read_velocity(ULN, response=ULN_XML)
    assert (v.seed_id, v.sampling_rate, v.units_in, v.t.size) == ("IU.ULN.00.LH1", 1.0, "counts", 10800)
    assert v.starttime == "2015-07-18T02:27:33.069538Z" and v.t[0] == 0.0
    assert "to velocity" in v.note and np.all(np.isfinite(v.velocity))
    v = read_velocity(KNET)
    assert (v.seed_id, v.sampling_rate, v.units_in) == ("BO.AKT013..EW", 100.0, "acceleration")
    assert "acceleration integrated once" in v.note and "calib" in v.note
    # the intensity reader goes through the same steps, to displacement
    note = read_intensity(KNET).note
    assert note.startswith(v.note.split("; acceleration")[0]) and "integrated twice" in note


# --- synthetic sines of known velocity -------------------------------------

def _write_mseed(tmp_path, x, name):
    import obspy

    tr = obspy.Trace(np.asarray(x, dtype=np.float64),
                     header=dict(network="XX", station="SYN", location="", channel="HHZ",
                                 sampling_rate=FS, starttime=obspy.UTCDateTime(2020, 1, 1)))
    path = tmp_path / name
    obspy.Stream([tr]).write(str(path), format="MSEED", encoding="FLOAT64")
    return path


def _packet(f, V0=0.02, t0=30.0, sigma=5.0):
    """d = (V0/w) g(t) cos(w t), g a Gaussian of width sigma centred in the
    record (1.5e-8 of its peak at the ends, as a record's quiet ends), and
    its exact first and second derivatives: (d, v, a)."""
    w = 2 * math.pi * f
    g = np.exp(-0.5 * ((T - t0) / sigma) ** 2)
    g1 = -(T - t0) / sigma ** 2 * g
    g2 = ((T - t0) ** 2 / sigma ** 4 - 1 / sigma ** 2) * g
    c, s = np.cos(w * T), np.sin(w * T)
    D0 = V0 / w
    return D0 * g * c, D0 * (g1 * c - w * g * s), D0 * (g2 * c - 2 * w * g1 * s - w ** 2 * g * c)


@pytest.mark.parametrize("units", ["displacement", "velocity", "acceleration"])
@pytest.mark.parametrize("f", [0.5, 2.0, 10.0])
def test_wave_packet_of_known_velocity_reads_back(tmp_path, f, units):
    d, v_true, a = _packet(f)
    x = {"displacement": d, "velocity": v_true, "acceleration": a}[units]
    r = read_velocity(_write_mseed(tmp_path, x, f"{units}.mseed"), units=units)
    assert r.units_in == units and r.seed_id == "XX.SYN..HHZ" and r.t.size == T.size
    # the whole record, ends included: measured worst 6e-8 of the peak
    # (the spectral division is exact; what is left is the packet's tails
    # that the taper and the high-pass ramp take off)
    pgv = np.max(np.abs(v_true))
    assert np.max(np.abs(r.velocity - v_true)) < 1e-6 * pgv
    assert abs(peak_ground_velocity(r.velocity) / pgv - 1) < 1e-6


# measured worst |v - v_true| / V0 in the interior (phase 0.4, 0.5 to 10 Hz):
# displacement 7e-4, velocity 1.6e-3; acceleration 5.8 %: a steady sine
# to the ends of the record is correlated with t, and the linear detrend
# (shared with read_intensity, which weighs it away by f^2) takes that
# trend out of the acceleration, a parabola ~1.5 V0 once integrated, which
# the high-pass ramp only mostly removes (demean alone: 1.4 % at 0.5 Hz,
# 7e-5 at 10 Hz).  A record quiet at its ends has no such trend (above)
SINE_TOL = {"displacement": 0.005, "velocity": 0.005, "acceleration": 0.07}


@pytest.mark.parametrize("units", ["displacement", "velocity", "acceleration"])
@pytest.mark.parametrize("f", [0.5, 2.0, 10.0])
def test_sine_of_known_velocity_reads_back(tmp_path, f, units):
    V0, w = 0.02, 2 * math.pi * f            # m/s
    v_true = V0 * np.cos(w * T + 0.4)
    x = {"displacement": V0 / w * np.sin(w * T + 0.4),
         "velocity": v_true,
         "acceleration": -V0 * w * np.sin(w * T + 0.4)}[units]
    r = read_velocity(_write_mseed(tmp_path, x, f"{units}.mseed"), units=units)
    # beyond the taper and 2 periods
    cut = TAPER_FRACTION * DURATION + 2 / f
    m = (r.t >= cut) & (r.t <= r.t[-1] - cut)
    assert np.max(np.abs(r.velocity[m] - v_true[m])) < SINE_TOL[units] * V0
    # the PGV of the samples: at 10 Hz in 100 Hz data they miss the crest by up to 2.6 %
    assert abs(np.max(np.abs(r.velocity[m])) / np.max(np.abs(v_true[m])) - 1) < SINE_TOL[units]


def test_bandpass_keeps_the_velocity_inside_the_band(tmp_path):
    # 1 cm/s at 2 Hz and 3 cm/s at 10 Hz, as displacement (measured: the
    # tone in the band to 2e-4 and 3e-6)
    x = 0.01 / (4 * math.pi) * np.sin(4 * math.pi * T) + 0.03 / (20 * math.pi) * np.sin(20 * math.pi * T)
    path = _write_mseed(tmp_path, x, "two.mseed")
    m = (T > 10.0) & (T < T[-1] - 10.0)
    for band, peak in [((1.0, 4.0), 0.01), ((6.0, 20.0), 0.03)]:
        r = read_velocity(path, units="displacement", bandpass=band)
        assert abs(np.max(np.abs(r.velocity[m])) / peak - 1) < 0.01
    assert "band-pass 6-20 Hz" in r.note and "displacement differentiated once" in r.note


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


# --- errors ------------------------------------------------------------------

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


def test_read_velocity_errors_name_their_key(tmp_path):
    path = _write_mseed(tmp_path, np.sin(T), "s.mseed")
    assert _key(read_velocity, tmp_path / "none.mseed", units="velocity")[0] == "file"
    assert _key(read_velocity, path)[0] == "units"
    assert _key(read_velocity, path, seed_id="XX.SYN..BHZ", units="velocity")[0] == "seed_id"
    assert _key(read_velocity, path, units="velocity", bandpass=(1.0, 60.0))[0] == "bandpass"
    assert _key(read_velocity, path, response=ULN_XML)[0] == "response"
    assert _key(read_velocity, KNET, units="velocity")[0] == "units"
