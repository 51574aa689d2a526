"""Rig bags for the gap diagnosis: the channel table, reading and input checks.

A rig bag holds the shaker platform (floor) acceleration and any subset of the measured
responses, all at one sample rate with common header stamps.

Channel mapping and sign conventions (x fore-and-aft, positive forward, as the twin):

==================  =======================================  ============================  ======
rig channel         topic, field                             twin output                   unit
==================  =======================================  ============================  ======
floor (input)       ``/rig/floor_accel`` accel.linear.x      floor acceleration (input)    m/s²
floor z (input)     ``/rig/floor_accel`` accel.linear.z      a_z of vertical_coupling      m/s²
seat_frame_accel    ``/rig/seat_frame_accel`` accel.linear.x seat_frame_accel (mobile part) m/s²
seat_accel          ``/rig/seat_accel`` accel.linear.x       lower_body_accel              m/s²
backrest_accel      ``/rig/backrest_accel`` accel.linear.x   upper_body_accel              m/s²
travel              ``/rig/suspension_travel`` vector.x      travel z0 = x_seat − x_floor  m
seat_pan_force      ``/rig/seat_pan_force`` force.x          seat_pan_force                N
backrest_force      ``/rig/backrest_force`` force.x          backrest_force                N
==================  =======================================  ============================  ======

Accelerations are absolute (inertial), as an accelerometer on the part reads them. Forces are
the force **of the seat on the body** (pan, resp. backrest), positive forward — the twin's
convention. A force plate that reports the body's action on the seat reads the opposite sign:
negate it before recording (the diagnosis flags a channel whose measured signal is
anti-correlated with the twin's, see :func:`seat_twin.gap.diagnose.diagnose`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from seat_twin.errors import BagError, SignalError

FLOOR_TOPIC = '/rig/floor_accel'

#: rig channel -> (topic, field, twin StepOutput attribute, unit)
CHANNELS: dict[str, tuple[str, str, str, str]] = {
    'seat_frame_accel': ('/rig/seat_frame_accel', 'accel.linear.x', 'seat_frame_accel',
                         'm/s^2'),
    'seat_accel': ('/rig/seat_accel', 'accel.linear.x', 'lower_body_accel', 'm/s^2'),
    'backrest_accel': ('/rig/backrest_accel', 'accel.linear.x', 'upper_body_accel', 'm/s^2'),
    'travel': ('/rig/suspension_travel', 'vector.x', 'travel', 'm'),
    'seat_pan_force': ('/rig/seat_pan_force', 'force.x', 'seat_pan_force', 'N'),
    'backrest_force': ('/rig/backrest_force', 'force.x', 'backrest_force', 'N'),
}
ACCEL_CHANNELS = ('seat_frame_accel', 'seat_accel', 'backrest_accel')

#: message type of each rig topic (for writing rig bags)
MSGTYPES = {
    FLOOR_TOPIC: 'geometry_msgs/msg/AccelStamped',
    '/rig/seat_frame_accel': 'geometry_msgs/msg/AccelStamped',
    '/rig/seat_accel': 'geometry_msgs/msg/AccelStamped',
    '/rig/backrest_accel': 'geometry_msgs/msg/AccelStamped',
    '/rig/suspension_travel': 'geometry_msgs/msg/Vector3Stamped',
    '/rig/seat_pan_force': 'geometry_msgs/msg/WrenchStamped',
    '/rig/backrest_force': 'geometry_msgs/msg/WrenchStamped',
}

#: where each rig channel is read from, by preset: channel -> (topic, field). ``floor`` and
#: ``floor_z`` are the input. ``rig``: the rig topics above; ``twin``: the topics that
#: ``seat-twin simulate --out`` and the live graph write (the twin's lower-body acceleration
#: stands for the seat surface, its upper-body acceleration for the backrest)
TOPIC_MAPS: dict[str, dict[str, tuple[str, str]]] = {
    'rig': {'floor': (FLOOR_TOPIC, 'accel.linear.x'), 'floor_z': (FLOOR_TOPIC, 'accel.linear.z'),
            **{c: (t, f) for c, (t, f, _a, _u) in CHANNELS.items()}},
    'twin': {'floor': ('/excitation', 'accel.linear.x'),
             'floor_z': ('/excitation', 'accel.linear.z'),
             'seat_frame_accel': ('/twin/seat_frame_accel', 'accel.linear.x'),
             'seat_accel': ('/twin/lower_body_accel', 'accel.linear.x'),
             'backrest_accel': ('/twin/upper_body_accel', 'accel.linear.x'),
             'travel': ('/twin/suspension_travel', 'vector.x'),
             'seat_pan_force': ('/twin/seat_pan_force', 'force.x'),
             'backrest_force': ('/twin/backrest_force', 'force.x')},
}


def topic_map(preset: str = 'rig', overrides: dict[str, str] | None = None
              ) -> dict[str, tuple[str, str]]:
    """Return the channel -> (topic, field) map of a preset with some topics replaced.

    Parameters
    ----------
    preset : str
        A key of :data:`TOPIC_MAPS`.
    overrides : dict, optional
        Channel (``floor``, ``floor_z`` or a key of :data:`CHANNELS`) -> ``TOPIC`` or
        ``TOPIC#FIELD`` (the field defaults to the preset's).

    Returns
    -------
    dict

    Raises
    ------
    ParameterError
        Unknown preset or channel (lists the known ones).
    """
    from seat_twin.errors import ParameterError

    if preset not in TOPIC_MAPS:
        raise ParameterError(f'unknown topic map {preset!r}; known: {sorted(TOPIC_MAPS)}',
                             quantity='topic_map')
    out = dict(TOPIC_MAPS[preset])
    for ch, spec in (overrides or {}).items():
        if ch not in out:
            raise ParameterError(f'unknown rig channel {ch!r} in a topic mapping; known: '
                                 f'{list(out)}', quantity='map')
        topic, _sep, fld = spec.partition('#')
        if not topic.startswith('/'):
            raise ParameterError(f'topic {topic!r} for channel {ch!r} must start with "/"',
                                 quantity='map')
        out[ch] = (topic, fld or out[ch][1])
    return out


FS_MIN_HZ, FS_MAX_HZ = 200.0, 2000.0
MIN_DURATION_S = 20.0


@dataclass
class RigRecord:
    """One rig recording on a uniform clock.

    Attributes
    ----------
        fs_hz: sample rate [Hz].
        floor_x: (N,) floor (platform) fore-and-aft acceleration [m/s²].
        floor_z: (N,) floor vertical acceleration [m/s²], or None when not recorded
            (all zeros in the bag counts as not recorded).
        channels: rig channel name -> (N,) measured values (units of :data:`CHANNELS`).
        t0_ns: header stamp of the first sample [ns].
        source: where the record came from (bag path), for messages.
    """

    fs_hz: float
    floor_x: np.ndarray
    floor_z: np.ndarray | None
    channels: dict[str, np.ndarray] = field(default_factory=dict)
    t0_ns: int = 0
    source: str = ''

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.floor_x.shape[0])

    @property
    def duration_s(self) -> float:
        """Duration [s]."""
        return self.n / self.fs_hz

    def slice(self, start: int, stop: int) -> 'RigRecord':
        """Return samples ``[start, stop)`` (views)."""
        return RigRecord(self.fs_hz, self.floor_x[start:stop],
                         None if self.floor_z is None else self.floor_z[start:stop],
                         {k: v[start:stop] for k, v in self.channels.items()},
                         self.t0_ns + int(round(start * 1e9 / self.fs_hz)), self.source)

    def check(self) -> 'RigRecord':
        """Raise :class:`SignalError` naming the channel if lengths, rate or values are wrong."""
        src = self.source or 'rig record'
        if not (FS_MIN_HZ * 0.99 <= self.fs_hz <= FS_MAX_HZ * 1.01):
            raise SignalError(f'{src}: sample rate {self.fs_hz:.1f} Hz outside '
                              f'{FS_MIN_HZ:.0f}-{FS_MAX_HZ:.0f} Hz')
        if self.duration_s < MIN_DURATION_S:
            raise SignalError(f'{src}: record is {self.duration_s:.1f} s long; the diagnosis '
                              f'needs at least {MIN_DURATION_S:.0f} s (training + held-out)')
        arrays = {'floor_x': self.floor_x, **self.channels}
        if self.floor_z is not None:
            arrays['floor_z'] = self.floor_z
        for name, v in arrays.items():
            if v.shape != (self.n,):
                raise SignalError(f'{src}: channel {name} has {v.shape[0]} samples, the floor '
                                  f'channel {self.n}; all channels must share one clock')
            if not np.all(np.isfinite(v)):
                i = int(np.flatnonzero(~np.isfinite(v))[0])
                raise SignalError(f'{src}: channel {name} has a non-finite value at sample {i}')
        if not self.channels:
            raise SignalError(f'{src}: no response channel; record at least one of '
                              f'{[CHANNELS[c][0] for c in CHANNELS]}')
        return self


def _uniform_rate(path: str, topic: str, t_ns: np.ndarray) -> float:
    from seat_twin.bags.rate import fit_rate  # the one estimator (robust fit on the index)

    d = np.diff(t_ns)
    if d.size == 0 or np.any(d <= 0):
        bad = int(np.flatnonzero(d <= 0)[0]) + 1 if d.size else 0
        raise SignalError(f'bag {path!r} topic {topic!r}: header stamps must strictly increase '
                          f'(sample {bad})')
    med = float(np.median(d))
    if np.max(np.abs(d - med)) > 0.05 * med:
        i = int(np.argmax(np.abs(d - med))) + 1
        raise SignalError(f'bag {path!r} topic {topic!r}: sample interval varies (median '
                          f'{med * 1e-6:.3f} ms, {d[i - 1] * 1e-6:.3f} ms at sample {i}); the '
                          f'diagnosis needs one uniform rate')
    return fit_rate(t_ns, f'bag {path!r} topic {topic!r}').fs_hz


def load_rig_bag(path: str | Path, topics: dict[str, tuple[str, str]] | None = None
                 ) -> RigRecord:
    """Read a rig bag (any storage rosbags opens) into a checked :class:`RigRecord`.

    Parameters
    ----------
    path : str or Path
        Bag directory or file.
    topics : dict, optional
        Channel -> (topic, field) (:func:`topic_map`; default the ``rig`` preset). Channels
        whose topic is absent are not recorded; ``floor`` is required.

    Returns
    -------
    RigRecord

    Raises
    ------
    BagError
        The bag cannot be read or has no floor topic (lists the topics present).
    SignalError
        Channels of different lengths, rates or stamps, or unusable values (names the topic
        and sample).
    """
    from seat_twin.bags.io import bag_topics, read_many

    topics = topics or TOPIC_MAPS['rig']
    floor_topic, floor_field = topics['floor']
    path = str(path)
    if not Path(path).exists():
        raise BagError(f'rig bag {path!r} does not exist')
    present = bag_topics(path)   # from the connections: the messages are read once, below
    if floor_topic not in present:
        hint = ''
        if '/excitation' in present and floor_topic != '/excitation':
            hint = ('; this looks like a bag of seat-twin simulate --out: read it with the '
                    '"twin" topic map')
        raise BagError(f'bag {path!r} has no {floor_topic!r} (the required platform '
                       f'acceleration); topics present: {sorted(present)}{hint}')
    names = [c for c in CHANNELS if c in topics and topics[c][0] in present]
    if not names:
        raise BagError(f'bag {path!r} has {floor_topic!r} but no response topic; expected at '
                       f'least one of {[topics[c][0] for c in CHANNELS if c in topics]}; '
                       f'topics present: {sorted(present)}')
    z_topic, z_field = topics.get('floor_z', (floor_topic, 'accel.linear.z'))
    req = [(floor_topic, floor_field), (z_topic, z_field)]
    req += [topics[c] for c in names]
    series = read_many(path, req)
    fx, fz = series[0], series[1]
    for s in series:
        s.validate(min_samples=2)
    fs = _uniform_rate(path, floor_topic, fx.t_ns)
    chans = {}
    for c, s in zip(names, series[2:], strict=True):
        if len(s) != len(fx):
            raise SignalError(f'bag {path!r}: topic {s.topic!r} has {len(s)} samples, '
                              f'{floor_topic!r} {len(fx)}; every channel must be sampled at '
                              f'the floor channel\'s stamps')
        fs_c = _uniform_rate(path, s.topic, s.t_ns)
        if abs(fs_c - fs) > 1e-3 * fs:
            raise SignalError(f'bag {path!r}: topic {s.topic!r} at {fs_c:.2f} Hz, '
                              f'{floor_topic!r} at {fs:.2f} Hz; one sample rate is required')
        dt = np.abs(s.t_ns - fx.t_ns)
        if dt.max() > 0.1e9 / fs:
            i = int(np.argmax(dt))
            raise SignalError(f'bag {path!r}: topic {s.topic!r} stamp at sample {i} differs '
                              f'from {floor_topic!r} by {dt[i] * 1e-6:.3f} ms; common stamps '
                              f'are required')
        chans[c] = s.values.copy()
    fz_vals = fz.values.copy()
    floor_z = fz_vals if np.any(fz_vals != 0.0) else None
    return RigRecord(fs, fx.values.copy(), floor_z, chans, int(fx.t_ns[0]), path).check()


def write_rig_bag(path: str | Path, record: RigRecord, metadata: dict | None = None,
                  t_ns: np.ndarray | None = None) -> Path:
    """Write ``record`` as a rig bag (rosbag2, MCAP) with the topics of :data:`CHANNELS`.

    Parameters
    ----------
    path : str or Path
        Bag directory to create.
    record : RigRecord
    metadata : dict, optional
        Written into the bag's metadata.
    t_ns : ndarray of int64, shape (N,), optional
        Header stamps [ns] (default: uniform from ``record.t0_ns``), e.g. with jitter.

    Returns
    -------
    Path
    """
    from seat_twin.bags.io import write_bag

    n = record.n
    if t_ns is None:
        t_ns = record.t0_ns + np.round(np.arange(n) * (1e9 / record.fs_hz)).astype(np.int64)
    fz = np.zeros(n) if record.floor_z is None else record.floor_z
    chans = {FLOOR_TOPIC: (MSGTYPES[FLOOR_TOPIC], t_ns,
                           np.column_stack([record.floor_x, np.zeros(n), fz]))}
    for c, v in record.channels.items():
        topic = CHANNELS[c][0]
        chans[topic] = (MSGTYPES[topic], t_ns, v)
    return write_bag(path, chans, metadata, frame_id='rig')
