"""The ``stress:`` section of a spec (every law), read with the checks of
:mod:`.load`::

    stress:
      - {kind: step, component: shear, amplitude: 0.05 MPa, start_time: 1700}
      - {kind: gaussian, component: normal, amplitude: -0.05 MPa, sigma: 2, center_time: 1700}
      - {kind: waveform, component: shear, file: data/IU.ULN.00.LH1.2015-07-18.mseed,
         response: data/IU.ULN.00.LH1.xml, bandpass: [0.01, 0.1], mapping: plane-wave,
         shear_modulus: 30 GPa, shear_wave_speed: 3.5 km/s, start_time: 1700}
      - {kind: table, component: shear, file: coulomb.csv}    # time_s, stress_MPa

Amplitudes in MPa (any pressure unit), signed: positive shear loads the
fault, positive normal clamps it.  Placement as for ``vibration`` (by time;
for STZ also by strain).  What each kind does: :mod:`.stress`.
"""
from __future__ import annotations

import difflib
from typing import Any

from .spec import MAPPINGS, STRESS_COMPONENTS, STRESS_KINDS, StressPulse, StressTable, StressWaveform

_PLACE = ("start_time", "start_strain", "end_time", "end_strain", "duration", "count", "period")
STRESS_KEYS = {
    "step": ("component", "amplitude", "start_time", "start_strain", "count", "period"),
    "window": ("component", "amplitude", *_PLACE),
    "hann": ("component", "amplitude", *_PLACE),
    "tukey": ("component", "amplitude", *_PLACE, "taper"),
    "gaussian": ("component", "amplitude", "center_time", "center_strain", "sigma", "count", "period"),
    "waveform": ("component", "file", "seed_id", "response", "bandpass", "units", "mapping",
                 "shear_modulus", "shear_wave_speed", "p_wave_speed", "lame_lambda",
                 "amplitude_peak", "time_scale", "start_time", "start_strain"),
    "table": ("component", "file"),
}
# the keys that place by the drive (a law's SpecSchema.places_by_drive: STZ's total strain)
_STRAIN_KEYS = ("start_strain", "end_strain", "center_strain")


def stress_list(ctx, v: Any, model: str) -> tuple:
    """The ``stress`` list: :class:`StressPulse`, :class:`StressWaveform`
    and :class:`StressTable`."""
    if v is None:
        return ()
    from .load import _list, _mapping
    out = []
    for i, item in enumerate(_list(ctx, v, "stress", allow_empty=True)):
        key = f"stress[{i}]"
        p = stress_entry(ctx, _mapping(ctx, item, key), key, model)
        if p.kind in ("waveform", "table") or p.amplitude != 0:
            out.append(p)   # amplitude 0 is no perturbation (a sweep's zero point): no terms at all
    return tuple(out)


def _choice(ctx, d: dict, k: str, key: str, names: tuple[str, ...]) -> str:
    """The required value of ``k``, one of ``names`` (a near miss named)."""
    from .load import _describe
    v = d.get(k)
    if v is None:
        raise ctx.error(f"{key}.{k}", f"required key is missing (one of {', '.join(names)})")
    if v not in names:
        near = difflib.get_close_matches(str(v), names, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ctx.error(f"{key}.{k}", f"expected one of {', '.join(names)}, got {_describe(v)}{hint}")
    return v


def _kind_and_keys(ctx, d: dict, key: str, model: str) -> str:
    from .load import _check_keys
    kind = _choice(ctx, d, "kind", key, STRESS_KINDS)
    if kind == "step":
        for k in ("duration", "end_time", "end_strain"):
            if k in d:
                raise ctx.error(f"{key}.{k}", "a step is a permanent change from its start: it has no "
                                f"{k}; use kind: window for a change that ends")
    from ..laws import MODELS, spec
    # a law's schema says whether it places by its drive; the seismicity-rate
    # model has no drive (time only)
    if model not in MODELS or not spec(model).places_by_drive:
        for k in _STRAIN_KEYS:
            if k in d:
                by = " and ".join(m for m in MODELS if spec(m).places_by_drive)
                raise ctx.error(f"{key}.{k}", f"placement by strain is for the {by} model, not for {model}; "
                                f"place it by time ({k.replace('strain', 'time')}, s)")
    _check_keys(ctx, d, ("kind", *STRESS_KEYS[kind]), key)
    return kind


def stress_entry(ctx, d: dict, key: str, model: str):
    """One entry of ``stress`` (or the pulse of a clock-advance block)."""
    from .load import _number, _placement
    kind = _kind_and_keys(ctx, d, key, model)
    component = _choice(ctx, d, "component", key, STRESS_COMPONENTS)
    if kind == "waveform":
        return _stress_waveform(ctx, d, key, component)
    if kind == "table":
        return _stress_table(ctx, d, key, component)
    amplitude = _number(ctx, d, "amplitude", key, unit="MPa", required=True)
    return StressPulse(kind=kind, component=component, amplitude=amplitude,
                       **_placement(ctx, d, key, kind))


def _stress_waveform(ctx, d: dict, key: str, component: str) -> StressWaveform:
    from .load import _describe, _number, _one_of, _read_now, _record_source
    from .stress import read_velocity_record
    source = _record_source(ctx, d, key)
    _one_of(ctx, d, key, ("mapping", "amplitude_peak"), "how the ground velocity becomes stress")
    mapping = d.get("mapping")
    if mapping is not None and mapping not in MAPPINGS:
        raise ctx.error(f"{key}.mapping", f"expected one of {', '.join(MAPPINGS)}, got {_describe(mapping)}")
    need = ()
    if mapping == "plane-wave":
        need = ("shear_modulus", "shear_wave_speed") if component == "shear" else ("shear_modulus", "p_wave_speed")
        for k in need:
            if d.get(k) is None:
                wave = "S" if component == "shear" else "P"
                raise ctx.error(f"{key}.{k}", f"required key is missing: the plane-wave mapping of a "
                                f"{component} stress ({wave} wave) needs {' and '.join(need)}")
    else:
        for k in ("shear_modulus", "shear_wave_speed", "p_wave_speed", "lame_lambda"):
            if k in d:
                raise ctx.error(f"{key}.{k}", "only for mapping: plane-wave; amplitude_peak scales the "
                                "record by itself")
    w = StressWaveform(
        component=component, **source, mapping=mapping,
        shear_modulus=_number(ctx, d, "shear_modulus", key, unit="MPa", lo=0.0, lo_open=True),
        shear_wave_speed=_number(ctx, d, "shear_wave_speed", key, unit="m/s", lo=0.0, lo_open=True),
        p_wave_speed=_number(ctx, d, "p_wave_speed", key, unit="m/s", lo=0.0, lo_open=True),
        lame_lambda=_number(ctx, d, "lame_lambda", key, unit="MPa", lo=0.0),
        amplitude_peak=_number(ctx, d, "amplitude_peak", key, unit="MPa"))
    _read_now(ctx, key, read_velocity_record, w)
    return w


def _stress_table(ctx, d: dict, key: str, component: str) -> StressTable:
    """A ``kind: table`` entry: its file (relative to the spec's folder)
    read and checked now (:func:`.stress.read_stress_table`), so that a bad
    table is refused at validation with the key."""
    from .load import _path
    from .stress import StressTableError, read_stress_table
    table = StressTable(file=_path(ctx, d, "file", key, required=True), component=component)
    try:
        read_stress_table(table.file)
    except StressTableError as exc:
        raise ctx.error(f"{key}.file", str(exc)) from None
    return table
