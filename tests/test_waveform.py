"""Seismogram -> vibration intensity (triggering.experiment.waveform).

The transform is checked on signals whose intensity A f^2 is known exactly
(sines, a Gaussian wave packet), directly and through files read back with
ObsPy; the shipped records (data/) are checked for their documented
identity and a physically plausible peak; every input error names its key.
"""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from triggering.experiment.waveform import (TAPER_FRACTION, WaveformError, intensity_from_displacement,
                                            read_intensity)

DATA = Path(__file__).resolve().parents[1] / "data"
KNET = DATA / "BO.AKT013..EW.1996-08-11.knet"
ULN = DATA / "IU.ULN.00.LH1.2015-07-18.mseed"
ULN_XML = DATA / "IU.ULN.00.LH1.xml"

FS, DURATION, A = 100.0, 60.0, 1e-3          # Hz, s, m
T = np.arange(int(FS * DURATION)) / FS


def _interior(t, f, edge=0.0, periods=2.0):
    """Samples more than ``edge`` s + ``periods`` periods from both ends."""
    cut = edge + periods / f
    return (t >= cut) & (t <= t[-1] - cut)


def _write(tmp_path, data, name="syn.mseed", fmt="MSEED", **header):
    import obspy

    hdr = dict(network="XX", station="SYN", location="", channel="HHZ", sampling_rate=FS,
               starttime=obspy.UTCDateTime(2020, 1, 1))
    hdr.update(header)
    st = obspy.Stream([obspy.Trace(np.asarray(x, dtype=np.float64), header=dict(hdr, **h))
                       for x, h in (data if isinstance(data, list) else [(data, {})])])
    path = tmp_path / name
    st.write(str(path), format=fmt, **({"encoding": "FLOAT64"} if fmt == "MSEED" else {}))
    return path


# --- the transform ---------------------------------------------------------

@pytest.mark.parametrize("f", [0.5, 2.0, 10.0])
@pytest.mark.parametrize("phase", [0.0, 0.7, 1.9])
def test_sine_gives_amplitude_times_frequency_squared(f, phase):
    # requirement: within 1 % of A f^2 more than 2 periods from the ends
    # (measured: 1e-10; the record is a whole number of cycles, so its
    # periodic extension is the sine itself)
    I = intensity_from_displacement(A * np.sin(2 * math.pi * f * T + phase), FS)
    m = _interior(T, f)
    err = np.max(np.abs(I[m] / (A * f ** 2) - 1))
    assert err < 0.01


@pytest.mark.parametrize("f", [0.53, 2.37, 10.37])
def test_sine_with_fractional_cycles_meets_the_edge_bound(f):
    # the record is no longer periodic: the analytic signal of a finite
    # record is uncertain by ~1/(pi w t) at t from an end (measured worst,
    # over phases: 3.3 % at 2 periods, 1.5 % at 5, 0.8 % at 10)
    for phase in np.linspace(0.0, math.pi, 5):
        I = intensity_from_displacement(A * np.sin(2 * math.pi * f * T + phase), FS)
        rel = I / (A * f ** 2) - 1
        assert np.max(np.abs(rel[_interior(T, f, periods=2)])) < 0.04
        assert np.max(np.abs(rel[_interior(T, f, periods=10)])) < 0.01


def test_gaussian_wave_packet_gives_envelope_times_frequency_squared():
    f, sigma, t0 = 2.0, 5.0, 30.0
    env = A * np.exp(-0.5 * ((T - t0) / sigma) ** 2)
    I = intensity_from_displacement(env * np.cos(2 * math.pi * f * T + 0.3), FS)
    m = np.abs(T - t0) < 3 * sigma
    rel = I[m] / (env[m] * f ** 2) - 1
    assert np.max(np.abs(rel)) < 0.01
    # and the error is the narrow-band correction (1 + x^2) / (w sigma)^2
    # of the docstring, x = (t - t0)/sigma: 2.5e-4 at the centre
    pred = (1 + ((T[m] - t0) / sigma) ** 2) / (2 * math.pi * f * sigma) ** 2
    assert np.allclose(rel, pred, rtol=0.05, atol=2e-5)


def test_two_tones_weigh_by_frequency_squared():
    # the high tone dominates although its displacement is 5x smaller:
    # the intensity is the acceleration envelope, A1 f1^2 + A2 f2^2 at most
    d = A * np.sin(2 * math.pi * 0.5 * T) + 0.2 * A * np.sin(2 * math.pi * 10.0 * T)
    I = intensity_from_displacement(d, FS)
    m = _interior(T, 0.5)
    slow, fast = A * 0.5 ** 2, 0.2 * A * 10.0 ** 2
    assert abs(I[m].max() / (fast + slow) - 1) < 1e-3
    assert abs(I[m].min() / (fast - slow) - 1) < 1e-3


def test_intensity_is_finite_and_non_negative():
    rng = np.random.default_rng(7)
    for d in (rng.standard_normal(5000),                       # white, to Nyquist
              np.cumsum(rng.standard_normal(5000)),            # random walk, not periodic
              np.r_[np.zeros(2000), np.sin(np.arange(1000)), np.zeros(2000)],
              np.zeros(500), np.ones(10)):
        I = intensity_from_displacement(d, FS)
        assert I.shape == d.shape
        assert np.all(np.isfinite(I)) and np.all(I >= 0)
    assert np.all(intensity_from_displacement(np.zeros(500), FS) == 0)


def test_transform_rejects_bad_arrays():
    with pytest.raises(ValueError, match="non-finite"):
        intensity_from_displacement(np.r_[0.0, np.nan, 1.0, 2.0], FS)
    with pytest.raises(ValueError, match="sampling rate"):
        intensity_from_displacement(np.zeros(10), 0.0)
    with pytest.raises(ValueError, match="1-D"):
        intensity_from_displacement(np.zeros((3, 3)), FS)


def test_module_does_not_import_obspy():
    code = ("import sys, triggering.experiment.waveform; "
            "sys.exit(1 if 'obspy' in sys.modules else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


# --- through files ---------------------------------------------------------

@pytest.mark.parametrize("fmt", ["MSEED", "SAC"])
@pytest.mark.parametrize("units", ["displacement", "velocity", "acceleration"])
@pytest.mark.parametrize("f", [0.5, 2.0, 10.0])
def test_sine_read_back_from_a_file(tmp_path, f, units, fmt):
    w = 2 * math.pi * f
    x = {"displacement": A * np.sin(w * T),
         "velocity": A * w * np.cos(w * T),
         "acceleration": -A * w ** 2 * np.sin(w * T)}[units]
    path = _write(tmp_path, x, name=f"syn.{fmt.lower()}", fmt=fmt)
    r = read_intensity(path, units=units)
    assert r.seed_id == "XX.SYN..HHZ" and r.sampling_rate == FS and r.units_in == units
    assert r.t[0] == 0.0 and r.t.size == T.size and r.starttime.startswith("2020-01-01T00:00:00")
    # away from the edges: the taper, then 2 periods (measured worst 6e-3:
    # 0.5 Hz acceleration, whose least-squares trend over 30 cycles the
    # linear detrend removes)
    m = _interior(r.t, f, edge=TAPER_FRACTION * DURATION)
    assert np.max(np.abs(r.intensity[m] / (A * f ** 2) - 1)) < 0.01


def test_bandpass_keeps_the_tone_inside_the_band(tmp_path):
    x = A * np.sin(2 * math.pi * 2.0 * T) + A * np.sin(2 * math.pi * 10.0 * T)
    path = _write(tmp_path, x)
    m = _interior(T, 2.0, edge=10.0)
    r = read_intensity(path, units="displacement", bandpass=(1.0, 4.0))
    assert np.max(np.abs(r.intensity[m] / (A * 4.0) - 1)) < 0.01
    r = read_intensity(path, units="displacement", bandpass=(6.0, 20.0))
    assert np.max(np.abs(r.intensity[m] / (A * 100.0) - 1)) < 0.01
    assert "band-pass 6-20 Hz" in r.note


def test_channel_chosen_by_seed_id(tmp_path):
    path = _write(tmp_path, [(A * np.sin(2 * math.pi * 2.0 * T), {"channel": "HHZ"}),
                             (3 * A * np.sin(2 * math.pi * 2.0 * T), {"channel": "HHN"})])
    r = read_intensity(path, seed_id="XX.SYN..HHN", units="displacement")
    m = _interior(T, 2.0, edge=5.0)
    assert r.seed_id == "XX.SYN..HHN"
    assert np.max(np.abs(r.intensity[m] / (3 * A * 4.0) - 1)) < 0.01


def test_short_gap_is_interpolated_long_gap_refused(tmp_path):
    import obspy

    x = A * np.sin(2 * math.pi * 2.0 * T)
    t0 = obspy.UTCDateTime(2020, 1, 1)
    short = _write(tmp_path, [(x[:3000], {}), (x[3003:], {"starttime": t0 + 30.03})], name="short.mseed")
    r = read_intensity(short, units="displacement")
    assert r.t.size == T.size and "1 gap(s) of at most 3 samples interpolated" in r.note
    long_ = _write(tmp_path, [(x[:3000], {}), (x[3100:], {"starttime": t0 + 31.0})], name="long.mseed")
    with pytest.raises(WaveformError, match=r"gap of 1 s \(100 samples\)") as e:
        read_intensity(long_, units="displacement")
    assert e.value.key == "file"


# --- the shipped records ---------------------------------------------------

def test_knet_record():
    # K-NET AKT013 E-W, M 5.9 of 1996-08-11, 81 km: ObsPy's calib makes
    # the counts m/s^2; header peak 4.383 gal.  Plausible peak intensity:
    # the acceleration envelope's peak / (4 pi^2), 1e-4 to 1e-2 m/s^2
    # (PGA 0.4 to 40 gal)
    r = read_intensity(KNET)
    assert (r.seed_id, r.sampling_rate, r.units_in) == ("BO.AKT013..EW", 100.0, "acceleration")
    assert r.starttime == "1996-08-10T18:12:24.000000Z" and r.t.size == 5900
    assert np.all(np.isfinite(r.intensity)) and np.all(r.intensity >= 0)
    peak = float(r.intensity.max())
    assert 1e-4 < peak < 1e-2
    # the envelope's peak is at or a little above the peak |a| of the header
    assert 1.0 <= peak * 4 * math.pi ** 2 / 0.04383 < 1.1
    assert "calib" in r.note and read_intensity(KNET, units="acceleration").intensity.max() == peak


def test_uln_record_with_response():
    # IU.ULN LH1, M 7.0 Santa Cruz Islands 2015-07-18 02:27:33 UTC at 78
    # degrees; the record starts at the origin time.  Plausible peak:
    # 1e-8 to 1e-5 m/s^2 (teleseismic S and surface waves, mm displacement
    # at 10-20 s), and it comes with S (iasp91: 1308 s after the origin)
    r = read_intensity(ULN, response=ULN_XML)
    assert (r.seed_id, r.sampling_rate, r.units_in) == ("IU.ULN.00.LH1", 1.0, "counts")
    assert r.starttime == "2015-07-18T02:27:33.069538Z" and r.t.size == 10800
    assert np.all(np.isfinite(r.intensity)) and np.all(r.intensity >= 0)
    assert 1e-8 < r.intensity.max() < 1e-5
    assert 1250 < r.t[np.argmax(r.intensity)] < 1400
    assert "response removed" in r.note


# --- errors ----------------------------------------------------------------

def _key(call, *args, **kw):
    with pytest.raises(WaveformError) as e:
        call(*args, **kw)
    return e.value.key, str(e.value)


def test_missing_or_foreign_file(tmp_path):
    key, msg = _key(read_intensity, tmp_path / "nowhere.mseed", units="velocity")
    assert key == "file" and "nowhere.mseed" in msg
    key, msg = _key(read_intensity, DATA / "README.md", units="velocity")
    assert key == "file" and "could not read" in msg


def test_seed_id_errors_list_the_ids(tmp_path):
    path = _write(tmp_path, [(np.sin(T), {"channel": c}) for c in ("HHZ", "HHN", "HHE")])
    key, msg = _key(read_intensity, path, seed_id="XX.SYN..BHZ", units="velocity")
    assert key == "seed_id" and all(i in msg for i in ("XX.SYN..HHE", "XX.SYN..HHN", "XX.SYN..HHZ"))
    key, msg = _key(read_intensity, path, units="velocity")
    assert key == "seed_id" and "3 channels" in msg and "XX.SYN..HHE" in msg


def test_units_errors(tmp_path):
    path = _write(tmp_path, np.sin(T))
    assert _key(read_intensity, path)[0] == "units"                      # neither units nor response
    assert _key(read_intensity, path, units="gal")[0] == "units"
    assert _key(read_intensity, path, units="counts")[0] == "units"      # counts need a response
    assert _key(read_intensity, ULN, response=ULN_XML, units="velocity")[0] == "units"
    key, msg = _key(read_intensity, KNET, units="velocity")
    assert key == "units" and "accelerations" in msg


@pytest.mark.parametrize("band", [(5.0, 1.0), (2.0, 2.0), (1.0, 50.0), (1.0, 60.0), (0.0, 5.0),
                                  (-1.0, 5.0), (1.0, float("nan")), ("a", "b"), (1.0,)])
def test_bad_bandpass(tmp_path, band):
    path = _write(tmp_path, np.sin(T))
    key, msg = _key(read_intensity, path, units="velocity", bandpass=band)
    assert key == "bandpass" and "fmin, fmax" in msg


def test_response_errors(tmp_path):
    path = _write(tmp_path, np.sin(T))
    key, msg = _key(read_intensity, path, response=tmp_path / "none.xml")
    assert key == "response" and "none.xml" in msg
    key, msg = _key(read_intensity, path, response=DATA / "README.md")
    assert key == "response"
    key, msg = _key(read_intensity, path, response=ULN_XML)   # no XX.SYN..HHZ in it
    assert key == "response" and "IU.ULN.00.LH1" in msg
