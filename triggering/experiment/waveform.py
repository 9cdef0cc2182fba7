"""Real seismograms as vibration and as stress: from a seismogram file to
the intensity time series that rho is made from, and to the ground velocity
whose plane-wave stress acts on the fault.

Lieou et al. (2015), Sec. II: "rho is proportional to the vibrational
amplitude, and the square of the frequency".  We read this as the intensity

    I(t) = A(t) f(t)^2          [m/s^2]

with A the displacement envelope (m) and f the instantaneous frequency (Hz).
For a narrow-band signal A f^2 = (acceleration envelope) / (4 pi^2), and that
is how it is computed (see :func:`intensity_from_displacement`): the analytic
acceleration's modulus over 4 pi^2.  Nothing else divides it; the scale from
I to rho belongs to the experiment (``rho_peak`` or ``rho_per_m_s2``).

:func:`read_intensity` is the I/O edge: it reads any format ObsPy reads,
picks one channel, turns the samples into ground displacement (response
removal, or integration of velocity / acceleration), optionally band-passes,
and applies the transform.  :func:`read_velocity` is the same edge with the
ground velocity (m/s) as its output, for the dynamic stress of a plane wave
(below).  ObsPy is imported inside them only, so importing this module
stays cheap.

Processing applied to a record, in order (each step is named in
``WaveformIntensity.note`` and ``GroundVelocity.note``; both readers share
it, step 3 ends in displacement for one and in velocity for the other):

1. gaps of at most ``MAX_GAP_SAMPLES`` samples are bridged by linear
   interpolation; longer gaps are refused (interpolating across them would
   invent ground motion);
2. mean and linear trend removed; cosine taper over ``TAPER_FRACTION`` of
   the record at each end (ObsPy's default), so that the record's periodic
   extension, which every FFT below assumes, is smooth;
3. to displacement (m), in the frequency domain, with the pre-filter
   (f1, f2, f3, f4): a cosine ramp from 0 at f1 to 1 at f2, and with a
   response also from 1 at f3 to 0 at f4.  f1, f2 = 2/T, 4/T (T the record
   length: slower motion is drift or tilt, not vibration, and it carries
   almost no intensity, which weighs f^2); f3, f4 = 0.6, 0.8 x Nyquist,
   below the digitiser's anti-alias roll-off (IU.ULN LH1: flat to 0.7 x
   Nyquist, down 40 % at 0.8 x), where deconvolution would amplify noise
   that the f^2 weighting then amplifies again;

   * with a response (StationXML): ObsPy's ``remove_response(output='DISP')``
     (``'VEL'`` for velocity) with that ``pre_filt`` and ``water_level=60``
     dB (ObsPy's default; a guard against notches inside the band, the
     pre-filter does the real work).  The samples are counts; ``stats.calib`` is not applied (the
     response carries the full gain);
   * without: the samples times ``stats.calib`` are in the SI ``units``
     given (m, m/s, m/s^2) and are divided by (2 pi i f)^k, k = 0, 1, 2
     (by (2 pi i f)^(k - 1) for velocity: displacement is differentiated),
     times the same low ramp.  The frequency domain, rather than cumulative
     trapezoids plus a high-pass, because it inverts differentiation exactly
     at every frequency: the trapezoid rule's gain (theta/2)/tan(theta/2),
     theta = 2 pi f / fs, is 0.97 at fs/10, so acceleration integrated twice
     would come out 6 % low at 10 Hz in 100 Hz data.  K-NET / KiK-net ASCII
     files are accelerations by definition (scale factor in gal; ObsPy's
     ``calib`` converts counts to m/s^2): ``units`` may be omitted for them;
4. optional band-pass: Butterworth, 4 poles, zero phase (forward and
   backward, so 8 poles in amplitude and -6 dB at the corners), of the
   displacement or of the velocity (the filter commutes with d/dt);
5. :func:`intensity_from_displacement` (read_intensity only).

The intensity within the taper (5 % of the record at each end), and within
about 1/fmin of the ends when band-passed, is shaped by the processing,
not only by the ground; so is the velocity.  And a steady signal that
fills the record to its ends is correlated with t: the linear detrend takes
that trend out (negligible in the intensity, which weighs it by f^2), and
out of an acceleration it leaves a slow drift in the velocity, up to 6 % of
a sine's velocity amplitude in the interior.  Motion inside a record that
is quiet at its ends, as a seismogram is, comes back to 1e-7.

Velocity is processed straight to velocity, not differentiated from the
processed displacement.  With a response, ObsPy deconvolves on a zero-padded
FFT and cuts the result back to the record, so the displacement it returns
is not periodic on the record (nor is a band-passed one: ``sosfiltfilt``
pads the ends) and a spectral derivative of it rings from the wrap; and the
60 dB water level is set on the displacement response, which clips other
frequencies than on the velocity response.  Measured on the shipped
records, the derivative of the displacement is 8.9 % above ObsPy's own
``remove_response(output='VEL')`` PGV at IU.ULN (no band-pass) and 2.6 times
it for K-NET AKT013 band-passed 0.1-10 Hz; processed straight to velocity
the PGVs agree with ObsPy's to 0.08 % and 0.03 % (tests/test_wave_stress.py).

Ground velocity as stress.  A plane wave of particle velocity v and speed c
strains the ground by v / c, so an S wave carries the shear stress
tau = G v / c_s and a P wave the normal stress sigma = (lambda + 2G) v / c_p
(:func:`dynamic_shear_stress`, :func:`dynamic_normal_stress`,
:func:`plane_wave_stress`; G PGV / c_s is the peak dynamic stress of
Hill et al. 1993, Gomberg et al. 1998, van der Elst & Savage 2015).  Units:
v m/s, G and lambda MPa, speeds m/s, stresses MPa.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

UNITS = ("displacement", "velocity", "acceleration")
TAPER_FRACTION = 0.05         # of the record, at each end (cosine)
MAX_GAP_SAMPLES = 5           # longer gaps are refused
MIN_SAMPLES = 64
LOW_RAMP = (2.0, 4.0)         # pre-filter f1, f2 in units of 1/T
HIGH_RAMP = (0.6, 0.8)        # pre-filter f3, f4 in units of Nyquist (response removal only)
WATER_LEVEL_DB = 60.0
BUTTER_POLES = 4

_KNET_FORMATS = ("KNET",)
_DERIVATIVE_ORDER = {"displacement": 0, "velocity": 1, "acceleration": 2}


class WaveformError(ValueError):
    """Bad waveform input.  ``.key`` is the spec sub-key at fault ('file',
    'seed_id', 'response', 'bandpass', 'units'; for the plane-wave stress
    'component', 'shear_modulus', 'shear_wave_speed', 'p_wave_speed',
    'lame_lambda'), ``.args[0]`` the message (what was expected and what
    was found)."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key = key


@dataclass(frozen=True)
class WaveformIntensity:
    t: np.ndarray            # s, from the first sample of the record (starts at 0)
    intensity: np.ndarray    # m/s^2: displacement envelope x (instantaneous frequency)^2
    seed_id: str
    sampling_rate: float     # Hz of t
    starttime: str           # ISO UTC of the first sample
    units_in: str            # what the file held: 'counts' (response removed), 'displacement', 'velocity', 'acceleration'
    note: str                # one line: processing applied


@dataclass(frozen=True)
class GroundVelocity:
    t: np.ndarray            # s, from the first sample of the record (starts at 0)
    velocity: np.ndarray     # m/s, ground velocity of the channel
    seed_id: str
    sampling_rate: float     # Hz of t
    starttime: str           # ISO UTC of the first sample
    units_in: str            # what the file held: 'counts' (response removed), 'displacement', 'velocity', 'acceleration'
    note: str                # one line: processing applied


# --- the transform -------------------------------------------------------

def intensity_from_displacement(d: np.ndarray, sampling_rate: float) -> np.ndarray:
    """Vibration intensity I = A f^2 (m/s^2 for d in m) of a displacement
    record d sampled at ``sampling_rate`` Hz.

    Computed as the envelope of the acceleration divided by 4 pi^2,

        I(t) = |z_a(t)| / (4 pi^2),   z_a = a + i H[a],   a = d'',

    z_a the analytic signal (H the Hilbert transform; Bracewell, *The Fourier
    Transform and Its Applications*, ch. 12; as a seismic trace attribute
    Taner, Koehler & Sheriff 1979, Geophysics 44, 1041).

    Why this is A f^2.  For a narrow-band d = A(t) cos phi(t) the analytic
    displacement is z = A e^{i phi} (Bedrosian 1963) and z'' = z_a =
    [A'' - A phi'^2 + i (2 A' phi' + A phi'')] e^{i phi}, so
    |z_a| = A phi'^2 [1 + O(eps^2)], eps the change of A and phi' per
    radian of phase.  For a Gaussian envelope of width sigma the relative
    error is (1 + (t - t0)^2 / sigma^2) / (2 pi f sigma)^2 (2.5e-4 at t0
    for f = 2 Hz, sigma = 5 s).  In other words the instantaneous frequency is
    estimated as f^2 = |z''| / (4 pi^2 |z|), the ratio of the acceleration
    and displacement envelopes, and I = |z| f^2.

    Why not A (phi'/2 pi)^2 with phi' = Im(z* z')/|z|^2, the textbook
    instantaneous frequency: it is negative and spiky where |z| is small,
    and A phi'^2 ~ |z'|^2 / |z| diverges at the zeros of z that interfering
    arrivals produce; and in a record with several frequencies the phase of
    z follows the component with the largest displacement, so A phi'^2
    reports the long-period part and misses the high-frequency shaking
    that the f^2 weighting is about.  |z_a| weighs each spectral component
    by f^2, is finite and >= 0 everywhere, and needs no regularisation.

    Numerics.  a = d'' is taken spectrally (multiplication by -(2 pi f)^2)
    when the record's periodic extension is smooth: a tapered record, or a
    whole number of cycles; this is exact at every frequency up to Nyquist.
    Otherwise the jump at the wrap would ring through the whole record
    (Gibbs, growing as f^2), so the spectral derivative is taken of the
    record multiplied by a C-infinity window that rises over the first and
    falls over the last ``min(128, n // 4)`` samples, and those end zones are
    filled with 16th-order central differences (lower order in the last 8
    samples).  Which case applies is decided by comparing the two spectral
    accelerations (periodic and windowed) just inside the end zones: the
    wrap's ringing decays only as 1/distance, so it shows there.  The
    Hilbert transform then uses the periodic extension of a.

    Edges.  The analytic signal of a finite record depends on the signal
    beyond its ends.  For a periodic or tapered record the periodic
    extension is the truth and I is exact to round-off; for any other the
    envelope within a few periods of an end is uncertain by about
    1/(pi w t) relative (w = 2 pi f, t the distance from the end).  For
    sines of arbitrary phase and non-integer cycle count (100 Hz, 60 s,
    0.5 to 10 Hz) the measured worst case is 2.5-3.3 % two periods in,
    1-1.5 % five periods in, 0.4-0.8 % ten periods in; zero padding instead
    of the periodic extension does no better.

    Returns an array like d, finite and >= 0.
    """
    from scipy.signal import hilbert

    d = np.asarray(d, dtype=float)
    fs = float(sampling_rate)
    if d.ndim != 1:
        raise ValueError(f"expected a 1-D displacement array, got shape {d.shape}")
    if d.size < 3:
        raise ValueError(f"expected at least 3 samples, got {d.size}")
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"expected a sampling rate > 0 (Hz), got {sampling_rate!r}")
    if not np.all(np.isfinite(d)):
        raise ValueError(f"displacement has {int(np.sum(~np.isfinite(d)))} non-finite samples")
    a = _acceleration(d - d.mean(), 1.0 / fs)
    out = np.abs(hilbert(a)) / (4.0 * math.pi ** 2)
    return out


_FD_HALF = 8           # half-width of the central difference: order 16
_END_ZONE = 128        # samples at each end filled by differences when not periodic
_PERIODIC_TOL = 1e-6   # periodic vs windowed spectral acceleration next to the end zones, relative to max |a|


def _acceleration(d: np.ndarray, dt: float) -> np.ndarray:
    """d'' (see intensity_from_displacement, Numerics)."""
    n = d.size
    ell = min(_END_ZONE, n // 4)
    if ell < 2 * _FD_HALF:
        return _fd_second_derivative(d, dt)
    a_per = _spectral_second_derivative(d, dt)
    # the same, windowed: exact where the window is 1, whatever the wrap
    w = np.ones(n)
    x = np.arange(1, ell) / ell
    ramp = 1.0 / (1.0 + np.exp(1.0 / x - 1.0 / (1.0 - x)))
    w[0] = w[-1] = 0.0
    w[1:ell] = ramp
    w[n - ell:n - 1] = ramp[::-1]
    a_win = _spectral_second_derivative(w * d, dt)
    inner = a_win[ell:n - ell]
    scale = float(np.max(np.abs(inner))) if inner.size else 0.0
    near = np.r_[ell:2 * ell, n - 2 * ell:n - ell]
    mismatch = float(np.max(np.abs(a_per[near] - a_win[near])))
    if mismatch <= _PERIODIC_TOL * scale or scale == 0.0 and mismatch == 0.0:
        return a_per
    a_fd = _fd_second_derivative(d, dt)
    a_win[:ell] = a_fd[:ell]
    a_win[n - ell:] = a_fd[n - ell:]
    return a_win


def _spectral_second_derivative(d: np.ndarray, dt: float) -> np.ndarray:
    from scipy.fft import irfft, rfft, rfftfreq

    n = d.size
    w = 2.0 * math.pi * rfftfreq(n, dt)
    return irfft(-(w ** 2) * rfft(d), n)


def _fornberg(z: float, x: np.ndarray, m: int) -> np.ndarray:
    """Weights of the m-th derivative at z from values at nodes x
    (Fornberg 1988, Math. Comp. 51, 699), numerically stable for high order."""
    n = len(x) - 1
    c = np.zeros((m + 1, n + 1))
    c1, c4 = 1.0, x[0] - z
    c[0, 0] = 1.0
    for i in range(1, n + 1):
        mn = min(i, m)
        c2, c5, c4 = 1.0, c4, x[i] - z
        for j in range(i):
            c3 = x[i] - x[j]
            c2 *= c3
            if j == i - 1:
                for k in range(mn, 0, -1):
                    c[k, i] = c1 * (k * c[k - 1, i - 1] - c5 * c[k, i - 1]) / c2
                c[0, i] = -c1 * c5 * c[0, i - 1] / c2
            for k in range(mn, 0, -1):
                c[k, j] = (c4 * c[k, j] - k * c[k - 1, j]) / c3
            c[0, j] = c4 * c[0, j] / c3
        c1 = c2
    return c[m]


def _fd_second_derivative(d: np.ndarray, dt: float) -> np.ndarray:
    """Second derivative by central differences, order 16 where the stencil
    fits, of order 2j at j samples from an end, one-sided (order 2) at the
    end samples.  Short stencils near the ends, not long one-sided ones:
    those amplify content above fs/5 (an error of x3 at fs/4)."""
    n = d.size
    p = min(_FD_HALF, (n - 1) // 2)
    a = np.empty(n)
    if p >= 1:
        c = _fornberg(0.0, np.arange(-p, p + 1, dtype=float), 2)
        a[p:n - p] = np.convolve(d, c[::-1], mode="valid")
    for j in range(1, p):
        c = _fornberg(0.0, np.arange(-j, j + 1, dtype=float), 2)
        a[j] = c @ d[:2 * j + 1]
        a[n - 1 - j] = c @ d[n - 1 - 2 * j:n]
    m = min(4, n)
    c = _fornberg(0.0, np.arange(m, dtype=float), 2)
    a[0] = c @ d[:m]
    a[n - 1] = c @ d[::-1][:m]
    return a / dt ** 2


# --- plane-wave stress -----------------------------------------------------

COMPONENTS = ("shear", "normal")


def peak_ground_velocity(velocity) -> float:
    """PGV = max |v| over the record (m/s for v in m/s): the amplitude the
    triggering literature reports, and by :func:`dynamic_shear_stress` the
    peak dynamic stress G PGV / c_s."""
    v = _finite_velocity(velocity)
    return float(np.max(np.abs(v))) if v.size else 0.0


def dynamic_shear_stress(velocity, shear_modulus: float, shear_wave_speed: float) -> np.ndarray:
    """Shear stress of a plane S wave, tau = G v / c_s (MPa for v in m/s,
    G in MPa, c_s in m/s).

    For u_y(x, t) = f(x - c_s t), v = du_y/dt = -c_s f' and the shear stress
    is G du_y/dx = -G v / c_s: the strain is the particle velocity over the
    wave speed, so tau = rho c_s v, the shear impedance times v (rho c_s^2 =
    G; Aki & Richards 2002, *Quantitative Seismology*, ch. 5; the strain
    estimate checked against strainmeters by Gomberg & Agnew 1996, BSSA 86,
    212).  This is the peak dynamic stress of remote triggering, G PGV / c_s
    (Hill et al. 1993, Science 260, 1617; Gomberg et al. 1998, JGR 103,
    24411; van der Elst & Savage 2015, JGR 120, 3406).  The sign follows v
    (the minus sign of a wave travelling towards +x is a matter of
    orientation, not modelled: the recorded component is taken to act whole
    on the fault, as on an optimally oriented one, an upper bound of the
    resolved stress).  For surface waves c_s stands for the
    phase velocity (Gomberg & Agnew 1996)."""
    G = _positive(shear_modulus, "shear_modulus", "shear modulus G (MPa)")
    c = _positive(shear_wave_speed, "shear_wave_speed", "shear-wave speed c_s (m/s)")
    return _finite_velocity(velocity) * (G / c)


def dynamic_normal_stress(velocity, shear_modulus: float, p_wave_speed: float,
                          lame_lambda: float | None = None) -> np.ndarray:
    """Normal stress of a plane P wave, sigma = (lambda + 2G) v / c_p (MPa
    for v in m/s, G and lambda in MPa, c_p in m/s).

    For u_x(x, t) = f(x - c_p t), du_x/dx = -v / c_p and sigma_xx = (lambda +
    2G) du_x/dx: the P-wave modulus times the strain, rho c_p v (rho c_p^2 =
    lambda + 2G; Aki & Richards 2002, ch. 5); positive is compression for v
    along the direction of travel.  ``lame_lambda`` defaults to G, a Poisson
    solid (nu = 1/4, c_p = sqrt(3) c_s); lambda = G (c_p^2 / c_s^2 - 2) is
    the value that agrees with both wave speeds.  Sign and orientation as in
    :func:`dynamic_shear_stress`."""
    G = _positive(shear_modulus, "shear_modulus", "shear modulus G (MPa)")
    c = _positive(p_wave_speed, "p_wave_speed", "P-wave speed c_p (m/s)")
    lam = G if lame_lambda is None else _number(lame_lambda, "lame_lambda", "Lame parameter lambda (MPa)")
    # the bulk modulus lambda + 2G/3 must be positive for a stable solid (nu > -1)
    if not lam + 2.0 * G / 3.0 > 0.0:
        raise WaveformError("lame_lambda", f"expected a Lame parameter lambda > -2G/3 = {-2.0 * G / 3.0:g} MPa "
                                           f"(a positive bulk modulus), got {lam:g}")
    return _finite_velocity(velocity) * ((lam + 2.0 * G) / c)


def plane_wave_stress(velocity, component: str, shear_modulus: float,
                      shear_wave_speed: float | None = None, p_wave_speed: float | None = None,
                      lame_lambda: float | None = None) -> np.ndarray:
    """The stress (MPa) that a ground velocity v (m/s) exerts as a plane
    wave: ``component`` 'shear', an S wave, :func:`dynamic_shear_stress`
    (needs ``shear_wave_speed``); 'normal', a P wave,
    :func:`dynamic_normal_stress` (needs ``p_wave_speed``; ``lame_lambda``
    defaults to G).  The speed the component does not use is ignored.
    Raises :class:`WaveformError` with the key at fault ('component',
    'shear_modulus', 'shear_wave_speed', 'p_wave_speed', 'lame_lambda')."""
    if component == "shear":
        if shear_wave_speed is None:
            raise WaveformError("shear_wave_speed", "a shear stress from a plane S wave, G v / c_s, needs the "
                                                    "shear-wave speed c_s (m/s); expected shear_wave_speed, got none")
        return dynamic_shear_stress(velocity, shear_modulus, shear_wave_speed)
    if component == "normal":
        if p_wave_speed is None:
            raise WaveformError("p_wave_speed", "a normal stress from a plane P wave, (lambda + 2G) v / c_p, needs "
                                                "the P-wave speed c_p (m/s); expected p_wave_speed, got none")
        return dynamic_normal_stress(velocity, shear_modulus, p_wave_speed, lame_lambda)
    raise WaveformError("component", f"expected one of {', '.join(COMPONENTS)}, got {component!r}")


def _number(value, key: str, what: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise WaveformError(key, f"expected the {what} as a number, got {value!r}") from None
    if not math.isfinite(x):
        raise WaveformError(key, f"expected a finite {what}, got {x:g}")
    return x


def _positive(value, key: str, what: str) -> float:
    x = _number(value, key, what)
    if not x > 0.0:
        raise WaveformError(key, f"expected a {what} > 0, got {x:g}")
    return x


def _finite_velocity(velocity) -> np.ndarray:
    v = np.asarray(velocity, dtype=float)
    if not np.all(np.isfinite(v)):
        raise ValueError(f"velocity has {int(np.sum(~np.isfinite(v)))} non-finite samples")
    return v


# --- reading ---------------------------------------------------------------

def read_intensity(path, *, seed_id: str | None = None, response: str | None = None,
                   bandpass: tuple[float, float] | None = None,
                   units: str | None = None) -> WaveformIntensity:
    """Intensity time series of one channel of a seismogram file.

    ``path``: any format ``obspy.read`` reads (MiniSEED, SAC, K-NET, ...).
    ``seed_id``: NET.STA.LOC.CHA of the channel (``tr.id``); may be omitted
    when the file holds one channel.  ``response``: a StationXML (or any
    ``obspy.read_inventory`` format) whose response converts the counts to
    ground motion.  ``units``: without a response, what ``data x
    stats.calib`` is: 'displacement' (m), 'velocity' (m/s) or
    'acceleration' (m/s^2); not needed for K-NET / KiK-net files
    (accelerations).  ``bandpass``: (fmin, fmax) Hz, zero-phase Butterworth
    applied to the displacement before the transform.

    The processing (gaps, detrend, taper, pre-filter, response removal or
    integration, band-pass) is described in the module docstring and named
    in the returned ``note``.  Raises :class:`WaveformError` naming the spec
    key at fault.
    """
    d, record, notes = _ground_motion(path, seed_id, response, bandpass, units, "displacement")
    intensity = intensity_from_displacement(d, record["sampling_rate"])
    notes.append("intensity = analytic-acceleration envelope / (4 pi^2)")
    return WaveformIntensity(intensity=intensity, note="; ".join(notes), **record)


def read_velocity(path, *, seed_id: str | None = None, response: str | None = None,
                  bandpass: tuple[float, float] | None = None,
                  units: str | None = None) -> GroundVelocity:
    """Ground velocity (m/s) of one channel of a seismogram file.

    The arguments, their checks and the processing are those of
    :func:`read_intensity` (module docstring), with velocity as the output:
    the response is removed to velocity (``output='VEL'``), or the SI
    samples are divided by (2 pi i f)^(k - 1), k = 0, 1, 2 for
    displacement, velocity, acceleration; ``bandpass`` filters the velocity.
    Raises :class:`WaveformError` naming the spec key at fault.
    """
    v, record, notes = _ground_motion(path, seed_id, response, bandpass, units, "velocity")
    return GroundVelocity(velocity=v, note="; ".join(notes), **record)


# the output of _ground_motion: its derivative order, ObsPy's name for it.
# Velocity is processed to velocity, not differentiated from the processed
# displacement: that one is not periodic on the record (ObsPy deconvolves
# zero-padded, the band-pass pads) and its water level is set on another
# response (module docstring, last paragraphs)
_OUTPUTS = {"displacement": (0, "DISP"), "velocity": (1, "VEL")}


def _ground_motion(path, seed_id, response, bandpass, units, output):
    """One channel of ``path`` as ground ``output`` ('displacement' or
    'velocity'), processed as the module docstring says: the samples (m or
    m/s), the record's t, seed_id, sampling_rate, starttime and units_in
    (the fields both readers return), and the notes of the steps."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise WaveformError("file", f"expected a seismogram file, found no file at {path}")
    if units is not None and units not in (*UNITS, "counts"):
        raise WaveformError("units", f"expected one of {', '.join(UNITS)} (SI: m, m/s, m/s^2), got {units!r}")
    if response is not None and units not in (None, "counts"):
        raise WaveformError("units", f"with a response the samples are counts; expected no units "
                                     f"(or 'counts'), got {units!r}")
    if response is None and units == "counts":
        raise WaveformError("units", "counts need a response (StationXML) to become ground motion; "
                                     "expected a response, got none")
    if response is not None and not os.path.isfile(os.fspath(response)):
        raise WaveformError("response", f"expected a StationXML file, found no file at {response}")

    import obspy

    try:
        st = obspy.read(path)
    except Exception as exc:  # ObsPy raises TypeError, ValueError, struct errors ... on foreign files
        raise WaveformError("file", f"expected a seismogram ObsPy can read (MiniSEED, SAC, K-NET, ...), "
                                    f"could not read {path}: {exc}") from None
    tr, merged = _select(st, seed_id, path)
    fs = float(tr.stats.sampling_rate)
    n = tr.stats.npts
    nyq = 0.5 * fs
    if n < MIN_SAMPLES:
        raise WaveformError("file", f"expected at least {MIN_SAMPLES} samples in {tr.id}, got {n}")
    band = _check_bandpass(bandpass, nyq)
    fmt = str(tr.stats.get("_format", "?"))
    notes = [f"read {fmt} {os.path.basename(path)}, {tr.id}"]
    if merged:
        notes.append(merged)

    if units is None and response is None:
        if fmt in _KNET_FORMATS:
            units = "acceleration"
        else:
            raise WaveformError("units", f"expected units (one of {', '.join(UNITS)}) or a response "
                                         f"for {tr.id} in {os.path.basename(path)}, got neither")
    if fmt in _KNET_FORMATS and units in ("displacement", "velocity"):
        raise WaveformError("units", f"K-NET/KiK-net records are accelerations (scale factor in gal); "
                                     f"expected 'acceleration' or no units, got {units!r}")

    x = np.asarray(tr.data, dtype=float)
    if not np.all(np.isfinite(x)):
        raise WaveformError("file", f"{tr.id} has {int(np.sum(~np.isfinite(x)))} non-finite samples")
    x = _detrend_taper(x)
    notes.append(f"demeaned, linear trend removed, {TAPER_FRACTION:.0%} cosine taper at each end")
    T = n / fs
    f1, f2 = LOW_RAMP[0] / T, LOW_RAMP[1] / T
    k_out, obspy_output = _OUTPUTS[output]

    if response is not None:
        units_in = "counts"
        pre_filt = (f1, f2, HIGH_RAMP[0] * nyq, HIGH_RAMP[1] * nyq)
        tr = tr.copy()
        tr.data = x
        inv = _read_inventory(response)
        _check_response(inv, tr, response)
        try:
            tr.remove_response(inventory=inv, output=obspy_output, pre_filt=pre_filt,
                               water_level=WATER_LEVEL_DB, zero_mean=False, taper=False)
        except Exception as exc:
            raise WaveformError("response", f"could not remove the response of {tr.id} with "
                                            f"{os.path.basename(response)}: {exc}") from None
        y = np.asarray(tr.data, dtype=float)
        notes.append(f"response removed with {os.path.basename(response)} to {output} "
                     f"(pre_filt {_hz(pre_filt)} Hz, water level {WATER_LEVEL_DB:g} dB)")
        if float(tr.stats.calib) != 1.0:
            notes.append(f"stats.calib {float(tr.stats.calib):.6g} not applied (the response carries the gain)")
    else:
        units_in = units
        calib = float(tr.stats.calib)
        k = _DERIVATIVE_ORDER[units]
        if calib != 1.0:
            x = x * calib
            notes.append(f"samples x calib {calib:.6g}" + (" (K-NET scale factor, counts to m/s^2)"
                                                           if fmt in _KNET_FORMATS else ""))
        y = _integrate_spectrally(x, fs, k - k_out, f1, f2)
        how = {-1: " differentiated once", 0: "", 1: " integrated once", 2: " integrated twice"}[k - k_out]
        notes.append(f"{units}{how} in the frequency domain (high-pass ramp {_hz((f1, f2))} Hz)")

    if band is not None:
        from scipy.signal import butter, sosfiltfilt

        sos = butter(BUTTER_POLES, band, btype="bandpass", fs=fs, output="sos")
        y = sosfiltfilt(sos, y)
        notes.append(f"band-pass {band[0]:g}-{band[1]:g} Hz (Butterworth {BUTTER_POLES} poles, zero phase)")

    record = dict(t=np.arange(n) / fs, seed_id=tr.id, sampling_rate=fs,
                  starttime=str(tr.stats.starttime), units_in=units_in)
    return y, record, notes


def _hz(values) -> str:
    return "/".join(f"{v:.3g}" for v in values)


def _select(st, seed_id, path):
    """The one trace of ``seed_id`` (segments merged), and a note on merging."""
    ids = sorted({tr.id for tr in st})
    name = os.path.basename(path)
    if seed_id is None:
        if len(ids) != 1:
            raise WaveformError("seed_id", f"{name} holds {len(ids)} channels ({', '.join(ids)}); "
                                           f"expected a seed_id naming one of them")
        seed_id = ids[0]
    elif seed_id not in ids:
        raise WaveformError("seed_id", f"expected a SEED id present in {name} (one of: {', '.join(ids)}), "
                                       f"got {seed_id!r}")
    parts = st.__class__([tr for tr in st if tr.id == seed_id])
    if len(parts) == 1:
        return parts[0], ""
    rates = sorted({float(tr.stats.sampling_rate) for tr in parts})
    if len(rates) > 1:
        raise WaveformError("file", f"{seed_id} in {name} comes in segments with different sampling rates "
                                    f"({', '.join(f'{r:g}' for r in rates)} Hz); expected one")
    parts.sort(keys=["starttime"])
    count = len(parts)
    widest, n_gaps = 0, 0
    for g in parts.get_gaps():
        # g[6] is the gap in s (negative: an overlap), g[7] the missing samples
        if g[6] > 0:
            n_gaps += 1
            widest = max(widest, int(g[7]))
            if g[7] > MAX_GAP_SAMPLES:
                raise WaveformError("file", f"{seed_id} in {name} has a gap of {g[6]:.6g} s ({g[7]} samples) "
                                            f"at {g[4]}; expected gaps of at most {MAX_GAP_SAMPLES} samples "
                                            f"(cut the record or fill the gap first)")
    try:
        parts.merge(method=1, fill_value="interpolate")
    except Exception as exc:
        raise WaveformError("file", f"could not merge the {len(parts)} segments of {seed_id} in {name}: {exc}") from None
    if len(parts) != 1 or np.ma.isMaskedArray(parts[0].data):
        raise WaveformError("file", f"could not merge the segments of {seed_id} in {name} into one record")
    what = f"{n_gaps} gap(s) of at most {widest} samples interpolated" if n_gaps else "overlaps merged"
    return parts[0], f"{count} segments merged, {what}"


def _check_bandpass(bandpass, nyq):
    if bandpass is None:
        return None
    try:
        fmin, fmax = (float(v) for v in bandpass)
    except (TypeError, ValueError):
        raise WaveformError("bandpass", f"expected (fmin, fmax) in Hz, got {bandpass!r}") from None
    if not (math.isfinite(fmin) and math.isfinite(fmax) and 0.0 < fmin < fmax < nyq):
        raise WaveformError("bandpass", f"expected (fmin, fmax) in Hz with 0 < fmin < fmax < {nyq:g} "
                                        f"(the Nyquist frequency), got ({fmin:g}, {fmax:g})")
    return fmin, fmax


def _detrend_taper(x: np.ndarray) -> np.ndarray:
    from scipy.signal import detrend
    from scipy.signal.windows import tukey

    return detrend(x, type="linear") * tukey(x.size, 2.0 * TAPER_FRACTION)


def _integrate_spectrally(x: np.ndarray, fs: float, p: int, f1: float, f2: float) -> np.ndarray:
    """x divided by (2 pi i f)^p: integrated p times, or differentiated for
    p = -1 (SI samples to displacement or velocity), times a cosine ramp from
    0 at f1 to 1 at f2 (zero frequency removed).  x is tapered, so its
    periodic extension is smooth and the division is exact at every
    frequency."""
    from scipy.fft import irfft, rfft, rfftfreq

    n = x.size
    f = rfftfreq(n, 1.0 / fs)
    ramp = np.clip((f - f1) / (f2 - f1), 0.0, 1.0)
    ramp = 0.5 * (1.0 - np.cos(math.pi * ramp))
    h = np.zeros(f.size, dtype=complex)
    pos = f > 0
    iw = 2j * math.pi * f[pos]
    h[pos] = ramp[pos] / iw ** p if p >= 0 else ramp[pos] * iw ** -p
    return irfft(rfft(x) * h, n)


def _read_inventory(response):
    import obspy

    try:
        return obspy.read_inventory(os.fspath(response))
    except Exception as exc:
        raise WaveformError("response", f"expected a StationXML file, could not read {response}: {exc}") from None


def _check_response(inv, tr, response):
    name = os.path.basename(os.fspath(response))
    try:
        resp = inv.get_response(tr.id, tr.stats.starttime)
    except Exception:
        have = sorted({f"{n.code}.{s.code}.{c.location_code}.{c.code}"
                       for n in inv for s in n for c in s})
        raise WaveformError("response", f"expected a response for {tr.id} at {tr.stats.starttime} in {name}, "
                                        f"found channels: {', '.join(have) or 'none'}") from None
    unit = (resp.instrument_sensitivity.input_units if resp.instrument_sensitivity else "") or ""
    if unit.upper() not in ("M", "M/S", "M/S**2", "M/S/S", "M/S2", "M/SEC", "M/SEC**2"):
        raise WaveformError("response", f"expected a ground-motion response (input units M, M/S or M/S**2) "
                                        f"for {tr.id} in {name}, got {unit or 'no units'}")
