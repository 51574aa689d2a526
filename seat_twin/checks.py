"""Input checks of sampled signals, shared by ISO 2631 evaluation, identification and graph.

A bad record is refused with a message that names it and says what was wrong.
"""
from __future__ import annotations

import math

import numpy as np

from seat_twin.errors import SignalError


def check_signal(values, name: str = 'signal', *, allow_empty: bool = False,
                 fs_hz: float | None = None) -> np.ndarray:
    """Return ``values`` as a 1-D float64 array, or raise a :class:`SignalError` saying why.

    Parameters
    ----------
    values : array_like
        Samples (any array-like of numbers).
    name : str
        What the samples are, for the message (e.g. ``'seat'``, a topic name).
    allow_empty : bool
        Accept a zero-length array (streaming chunks).
    fs_hz : float, optional
        Sample rate [Hz]; if given, the message reports the time of the first bad sample.

    Returns
    -------
    numpy.ndarray
        (N,) float64.

    Raises
    ------
    SignalError
        Not 1-D, empty (unless allowed), or NaN/inf samples (count, first indices and time).
    """
    try:
        x = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise SignalError(f'{name}: expected an array of numbers, got {type(values).__name__}') \
            from exc
    if x.ndim != 1:
        raise SignalError(f'{name}: expected a 1-D array of samples, got shape {x.shape}')
    if x.size == 0 and not allow_empty:
        raise SignalError(f'{name}: the record is empty (0 samples); expected at least 1')
    bad = ~np.isfinite(x)
    if bad.any():
        idx = np.flatnonzero(bad)
        n_nan = int(np.count_nonzero(np.isnan(x)))
        where = ', '.join(str(int(i)) for i in idx[:5]) + (', ...' if idx.size > 5 else '')
        when = f' (t = {idx[0] / fs_hz:.6g} s)' if fs_hz else ''
        raise SignalError(f'{name}: {idx.size} of {x.size} samples are not finite '
                          f'({n_nan} NaN, {idx.size - n_nan} inf), at indices {where}; first '
                          f'at index {int(idx[0])}{when}. Expected finite accelerations; '
                          'remove or interpolate the bad samples first')
    return x


def check_sample_rate_hz(fs_hz: float) -> float:
    """Return ``fs_hz`` as a float, or raise :class:`SignalError` unless finite and > 0 Hz."""
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError) as exc:
        raise SignalError(f'sample rate fs_hz={fs_hz!r}: expected a number in Hz') from exc
    if not math.isfinite(fs) or fs <= 0:
        raise SignalError(f'sample rate fs_hz={fs!r}: expected a finite positive number in Hz')
    return fs


__all__ = ['check_signal', 'check_sample_rate_hz']


def check_uniform_stamps(t_ns, period_ns: float, what: str, needed_by: str,
                         tolerance: float = 0.05) -> None:
    """Raise a :class:`SignalError` if stamp intervals stray from ``period_ns``.

    Parameters
    ----------
    t_ns : array_like of int, shape (N,)
        Header stamps [ns].
    period_ns : float
        Sample period [ns] the record should keep.
    what : str
        The record, for the message (file and topic).
    needed_by : str
        What needs uniform sampling, for the message (e.g. ``'Welch spectra'``).
    tolerance : float
        Largest accepted relative deviation of an interval from ``period_ns`` [1].

    Raises
    ------
    SignalError
        An interval differs from the period by more than ``tolerance``: how many, the first
        one and its length.
    """
    d = np.diff(np.asarray(t_ns, dtype=np.int64)).astype(np.float64)
    bad = np.flatnonzero(np.abs(d - period_ns) > tolerance * period_ns)
    if bad.size:
        i = int(bad[0])
        raise SignalError(f'{what} is not uniformly sampled: {bad.size} interval(s) differ from '
                          f'{period_ns * 1e-6:.6g} ms by more than {100 * tolerance:g} %, first '
                          f'between samples {i} and {i + 1} ({d[i] * 1e-6:.6g} ms); '
                          f'{needed_by} need(s) a uniform record', quantity='record')
