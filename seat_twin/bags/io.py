"""Read and write acceleration recordings as bags (rosbags; no rclpy).

Reading (:func:`read_series`, :func:`read_many`, :func:`bag_info`) works on anything rosbags'
``AnyReader`` opens: rosbag2 directories (MCAP or sqlite3 storage), a bare ``.mcap`` file and a
ROS 1 ``.bag`` file. Bags are opened through :func:`seat_twin.bags.storage.open_bag`, which
checks a ``metadata.yaml`` against its MCAP files and recovers the messages of an MCAP file
that was cut short, with a warning naming the file (nothing is lost or trusted silently).
Writing (:func:`write_bag`) produces rosbag2 directories, format version 9, MCAP storage with
zstd-compressed chunks.

Supported message types and fields (values in SI units, m/s^2 for accelerations, N for forces):

================================  ===============================================================
``geometry_msgs/msg/AccelStamped``  ``accel.linear.{x,y,z}``, ``accel.angular.{x,y,z}``
``sensor_msgs/msg/Imu``             ``linear_acceleration.{x,y,z}`` (alias ``accel.linear.*``),
                                    ``angular_velocity.{x,y,z}``, ``orientation.{x,y,z,w}``
``geometry_msgs/msg/Vector3Stamped``  ``vector.{x,y,z}``
``geometry_msgs/msg/WrenchStamped`` ``wrench.force.{x,y,z}`` (alias ``force.*``),
                                    ``wrench.torque.*``
================================  ===============================================================

Time base: every sample is stamped with its **header stamp** (``t_ns``, integer ns); the bag's
log (receive) time is kept beside it as ``log_ns``.

Bad samples policy: reading never drops or reorders anything. A :class:`Series` holds the
samples exactly as recorded, in bag (log-time) order, and counts what is wrong with them:
``n_nonfinite`` (NaN/inf values), ``n_backwards`` (header stamp earlier than the previous one)
and ``n_repeated`` (equal to the previous one). :meth:`Series.validate` raises
:class:`~seat_twin.errors.SignalError` naming the topic and the first bad sample index;
:meth:`Series.cleaned` returns a copy without the bad samples plus a count of what was removed,
for callers (the excitation node) that choose a counted, logged skip.

Resampling (:func:`resample`) is never implicit: a tool that needs another rate asks for it
(``seat-twin bag export --resample HZ``), by ``scipy.signal.resample_poly``.

Speed: decoding uses a vectorised path for the fixed-layout types above (little-endian CDR and
ROS 1 serialisation, one ``numpy`` view over all messages of a connection, the one codec
:mod:`seat_twin.bags.cdr`), checked against rosbags' own deserialiser in
``test/test_bags_io.py``; other encodings fall back to rosbags' deserialiser. Writing builds
all CDR messages in one ``numpy`` array.

Sign convention: x fore-and-aft, positive forward (a deceleration is negative x), z vertical.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from seat_twin.bags.cdr import (
    ACCEL_STAMPED,
    IMU,
    LAYOUTS,
    SUPPORTED_TYPES,
    VECTOR3_STAMPED,
    WRENCH_STAMPED,
    decode,
    encode,
)
from seat_twin.bags.rate import fit_rate
from seat_twin.checks import check_uniform_stamps
from seat_twin.errors import BagError, ParameterError, SignalError

# Which 3-vector write_bag fills for each type.
_WRITE_VECTOR = {
    ACCEL_STAMPED: 'accel.linear',
    IMU: 'linear_acceleration',
    VECTOR3_STAMPED: 'vector',
    WRENCH_STAMPED: 'wrench.force',
}

_SHORT_TYPES = {t.split('/')[-1]: t for t in SUPPORTED_TYPES}
_SHORT_TYPES.update({t.replace('/msg/', '/'): t for t in SUPPORTED_TYPES})


def normalize_msgtype(msgtype: str) -> str:
    """Return the full type name: ``'AccelStamped'`` -> ``'geometry_msgs/msg/AccelStamped'``.

    Parameters
    ----------
    msgtype : str
        Full name, ``pkg/Type`` or the bare type name of a supported type.

    Returns
    -------
    str
        The full name (unchanged when not a supported type).
    """
    if msgtype in LAYOUTS:
        return msgtype
    return _SHORT_TYPES.get(msgtype, msgtype)


def resolve_field(msgtype: str, field: str) -> tuple[str, int]:
    """Map ``field`` of ``msgtype`` to its canonical name and double index in the layout.

    ``accel.linear.*`` is accepted for Imu as an alias of ``linear_acceleration.*``, and
    ``force.*`` / ``torque.*`` for WrenchStamped as ``wrench.force.*`` / ``wrench.torque.*``.

    Parameters
    ----------
    msgtype : str
        Message type (full or short name).
    field : str
        Dotted field name.

    Returns
    -------
    (str, int)
        Canonical field name and its position among the message's doubles.

    Raises
    ------
    BagError
        The type is unsupported or the field does not exist (lists the valid fields).
    """
    mt = normalize_msgtype(msgtype)
    if mt not in LAYOUTS:
        raise BagError(f'message type {msgtype!r} is not supported; expected one of '
                       f'{list(SUPPORTED_TYPES)}')
    layout = LAYOUTS[mt]
    name = field
    if mt == IMU and field.startswith('accel.linear.'):
        name = 'linear_acceleration.' + field.split('.')[-1]
    if mt == WRENCH_STAMPED and field.startswith(('force.', 'torque.')):
        name = 'wrench.' + field
    if name not in layout:
        valid = [f for f in layout if '[' not in f]
        raise BagError(f'field {field!r} does not exist in {mt}; expected one of {valid}')
    return name, layout.index(name)


@dataclass
class Series:
    """One scalar channel read from a bag.

    Attributes
    ----------
    t_ns : numpy.ndarray of int64, shape (N,)
        Header stamps in ns since the epoch (as recorded, not re-sorted).
    values : numpy.ndarray of float64, shape (N,)
        The field's values in SI units (m/s^2 for accelerations, N for forces, m for travel).
    topic, msgtype, field : str
        Where they came from (``field`` canonical, e.g. ``linear_acceleration.x`` when
        ``accel.linear.x`` was asked of an Imu topic).
    log_ns : numpy.ndarray of int64, shape (N,)
        The bag's log (receive) timestamps in ns.
    path : str
        The bag read.
    n_nonfinite, n_backwards, n_repeated : int
        Counts of NaN/inf values, stamps earlier than their predecessor, stamps equal to their
        predecessor (see module docstring).
    frame_id : str
        Header frame_id of the first message.
    notes : list of str
        Warnings about the bag it came from (recovered from a cut file, metadata.yaml
        inconsistent; :func:`seat_twin.bags.storage.open_bag`), empty when none.
    """

    t_ns: np.ndarray
    values: np.ndarray
    topic: str
    msgtype: str
    field: str
    log_ns: np.ndarray | None = None
    path: str = ''
    n_nonfinite: int = 0
    n_backwards: int = 0
    n_repeated: int = 0
    frame_id: str = ''
    notes: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.t_ns = np.asarray(self.t_ns, dtype=np.int64)
        self.values = np.asarray(self.values, dtype=np.float64)
        if self.log_ns is None:
            self.log_ns = self.t_ns.copy()
        self.log_ns = np.asarray(self.log_ns, dtype=np.int64)
        if self.t_ns.shape != self.values.shape or self.t_ns.ndim != 1:
            raise SignalError(f'{self.topic}: t_ns {self.t_ns.shape} and values '
                              f'{self.values.shape} must be equal-length 1-D arrays')
        self.n_nonfinite = int(np.count_nonzero(~np.isfinite(self.values)))
        d = np.diff(self.t_ns)
        self.n_backwards = int(np.count_nonzero(d < 0))
        self.n_repeated = int(np.count_nonzero(d == 0))

    def __len__(self) -> int:
        return int(self.t_ns.shape[0])

    @property
    def t_s(self) -> np.ndarray:
        """(N,) float64, seconds since the first sample's stamp."""
        if not len(self):
            return np.zeros(0)
        return (self.t_ns - self.t_ns[0]).astype(np.float64) * 1e-9

    @property
    def fs_hz(self) -> float:
        """Sample rate [Hz] of the header stamps (nan with fewer than two increasing stamps).

        The one estimator, :func:`seat_twin.bags.rate.fit_rate`.
        """
        try:
            return fit_rate(self.t_ns, f'{self.path} {self.topic}').fs_hz
        except SignalError:
            return math.nan

    @property
    def duration_s(self) -> float:
        """Last minus first stamp, s."""
        return float(self.t_ns[-1] - self.t_ns[0]) * 1e-9 if len(self) else 0.0

    @property
    def ok(self) -> bool:
        """True when no sample is non-finite and stamps strictly increase."""
        return not (self.n_nonfinite or self.n_backwards or self.n_repeated)

    def problems(self) -> list[str]:
        """Return a human-readable list of what is wrong (empty if :attr:`ok`), with indices."""
        out = []
        if self.n_nonfinite:
            i = int(np.flatnonzero(~np.isfinite(self.values))[0])
            out.append(f'{self.n_nonfinite} non-finite value(s), first at sample {i}')
        d = np.diff(self.t_ns)
        if self.n_backwards:
            i = int(np.flatnonzero(d < 0)[0]) + 1
            out.append(f'{self.n_backwards} stamp(s) going backwards, first at sample {i} '
                       f'({self.t_ns[i]} ns after {self.t_ns[i - 1]} ns)')
        if self.n_repeated:
            i = int(np.flatnonzero(d == 0)[0]) + 1
            out.append(f'{self.n_repeated} repeated stamp(s), first at sample {i}')
        return out

    def validate(self, min_samples: int = 1) -> 'Series':
        """Return self if usable.

        Parameters
        ----------
        min_samples : int
            Least number of samples accepted.

        Returns
        -------
        Series
            ``self``.

        Raises
        ------
        SignalError
            Too few samples, or a problem of :meth:`problems` (names topic, problem and index).
        """
        if len(self) < min_samples:
            raise SignalError(f'{self.path}: topic {self.topic!r} has {len(self)} samples, '
                              f'expected at least {min_samples}')
        probs = self.problems()
        if probs:
            raise SignalError(f'{self.path}: topic {self.topic!r} field {self.field!r}: '
                              + '; '.join(probs))
        return self

    def cleaned(self) -> tuple['Series', dict[str, int]]:
        """Copy without non-finite samples and without stamps that do not increase.

        A sample is kept only when its stamp exceeds the latest kept stamp, so the result
        strictly increases.

        Returns
        -------
        (Series, dict)
            The copy and the counts removed, ``{'nonfinite': n, 'backwards': n}``.
        """
        finite = np.isfinite(self.values)
        t = self.t_ns
        keep = finite.copy()
        # a sample is kept only if its stamp exceeds the running max of kept stamps before it
        run_max = np.maximum.accumulate(np.where(finite, t, np.iinfo(np.int64).min))
        prev_max = np.concatenate(([np.iinfo(np.int64).min], run_max[:-1]))
        mono = t > prev_max
        keep &= mono
        removed = {'nonfinite': int(np.count_nonzero(~finite)),
                   'backwards': int(np.count_nonzero(finite & ~mono))}
        s = Series(t_ns=t[keep], values=self.values[keep], topic=self.topic,
                   msgtype=self.msgtype, field=self.field, log_ns=self.log_ns[keep],
                   path=self.path, frame_id=self.frame_id, notes=list(self.notes))
        return s, removed


# --------------------------------------------------------------------------------- reading
def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def open_reader(path: str | Path):
    """Open ``path`` after checking it (:func:`seat_twin.bags.storage.open_bag`).

    Parameters
    ----------
    path : str or Path
        rosbag2 directory, ``.mcap`` file or ROS 1 ``.bag``.

    Returns
    -------
    reader
        An opened rosbags ``AnyReader`` (or the recovered messages of a cut MCAP file, with
        the same interface); the caller closes it.

    Raises
    ------
    BagError
        Missing path, or nothing readable (names the file and the fix).
    """
    from seat_twin.bags.storage import open_bag

    return open_bag(path)[0]


def bag_topics(path: str | Path) -> dict[str, str]:
    """Return topic -> message type of a bag, from its connections (no message is read).

    What :func:`bag_info` lists under ``topics``, without reading the messages: a topic
    that has a connection but no message is listed too (reading it then gives an empty
    series). Several types on one topic are joined by commas, as in :func:`bag_info`.

    Raises
    ------
    BagError
        Missing path, or nothing readable (names the file and the fix).
    """
    from seat_twin.bags.storage import open_bag

    reader, _check = open_bag(path)
    try:
        types = _connection_types(reader)
    finally:
        reader.close()
    return {t: ','.join(sorted(v)) for t, v in sorted(types.items())}


def _connection_types(reader) -> dict[str, set[str]]:
    """Topic -> the message types of its connections (an opened reader; nothing read)."""
    types: dict[str, set[str]] = {}
    for c in reader.connections:
        types.setdefault(c.topic, set()).add(c.msgtype)
    return types


def _topics_present(reader) -> str:
    items = sorted(_connection_types(reader).items())
    return ', '.join(f'{t} [{m}]' for t, ms in items for m in sorted(ms)) or '(none)'


def _decode_slow(reader, raws: list[bytes], msgtype: str, fields: Sequence[str]):
    stamps = np.empty(len(raws), dtype=np.int64)
    vals = {f: np.empty(len(raws)) for f in fields}
    frame = ''
    for k, raw in enumerate(raws):
        msg = reader.deserialize(raw, msgtype)
        st = msg.header.stamp
        stamps[k] = int(st.sec) * 1_000_000_000 + int(st.nanosec)
        frame = msg.header.frame_id
        for f in fields:
            obj = msg
            for part in f.replace('[', '.[').split('.'):
                if part.startswith('['):
                    obj = obj[int(part[1:-1])]
                else:
                    obj = getattr(obj, part)
            vals[f][k] = float(obj)
    return stamps, vals, frame


def read_many(path: str | Path, requests: Iterable[tuple[str, str]]) -> list[Series]:
    """Read several (topic, field) channels from one bag in one pass.

    Parameters
    ----------
    path : str or Path
        rosbag2 directory, ``.mcap`` file or ROS 1 ``.bag``.
    requests : iterable of (str, str)
        (topic, field) pairs, e.g. ``[('/floor/accel', 'accel.linear.x'),
        ('/floor/accel', 'accel.linear.z')]``.

    Returns
    -------
    list of Series
        One per request, in request order; each carries the bag's warnings in ``notes``.

    Raises
    ------
    BagError
        Missing path, malformed file with nothing to recover, topic absent (lists topics
        present with their types), unsupported type or field.
    """
    from seat_twin.bags.storage import open_bag

    requests = list(requests)
    reader, check = open_bag(path)
    try:
        by_topic: dict[str, list] = {}
        for c in reader.connections:
            by_topic.setdefault(c.topic, []).append(c)
        plan = []
        for topic, fld in requests:
            if topic not in by_topic:
                raise BagError(f'bag {str(path)!r} has no topic {topic!r}; topics present: '
                               f'{_topics_present(reader)}')
            types = {normalize_msgtype(c.msgtype) for c in by_topic[topic]}
            if len(types) != 1:
                raise BagError(f'bag {str(path)!r} topic {topic!r} carries several types '
                               f'{sorted(types)}; expected one')
            mt = types.pop()
            if mt not in LAYOUTS:
                raise BagError(f'bag {str(path)!r} topic {topic!r} has type {mt}, which is not '
                               f'supported; expected one of {list(SUPPORTED_TYPES)}')
            name, idx = resolve_field(mt, fld)
            plan.append((topic, mt, name, idx))
        topics = {p[0] for p in plan}
        conns = [c for c in reader.connections if c.topic in topics]
        raws: dict[str, list[bytes]] = {t: [] for t in topics}
        logs: dict[str, list[int]] = {t: [] for t in topics}
        try:
            for conn, log_ns, raw in reader.messages(connections=conns):
                raws[conn.topic].append(raw)
                logs[conn.topic].append(log_ns)
        except BagError:
            raise
        except Exception as exc:
            raise BagError(f'bag {str(path)!r} could not be read to the end: '
                           f'{type(exc).__name__}: {exc} (malformed or truncated file; '
                           f'seat-twin bag repair {path} OUT copies what can be '
                           'read)') from exc
        ros1 = not reader.is2
        decoded: dict[str, tuple] = {}
        for topic in topics:
            entries = [p for p in plan if p[0] == topic]
            mt = entries[0][1]
            idxs = sorted({p[3] for p in entries})
            rl = raws[topic]
            res = None
            if rl:
                try:
                    res = decode(rl, mt, idxs, ros1=ros1)
                except Exception:  # noqa: BLE001 - any layout surprise -> exact slow path
                    res = None
            if res is not None:
                stamps, byidx, frame = res
                vals = {LAYOUTS[mt][i]: v for i, v in byidx.items()}
            elif rl:
                try:
                    stamps, vals, frame = _decode_slow(reader, rl, mt,
                                                       [LAYOUTS[mt][i] for i in idxs])
                except Exception as exc:
                    raise BagError(f'bag {str(path)!r} topic {topic!r}: message cannot be '
                                   f'decoded as {mt}: {type(exc).__name__}: {exc}') from exc
            else:
                stamps, vals, frame = (np.zeros(0, np.int64),
                                       {LAYOUTS[mt][i]: np.zeros(0) for i in idxs}, '')
            decoded[topic] = (stamps, vals, frame, np.asarray(logs[topic], dtype=np.int64))
        out = []
        for topic, mt, name, _idx in plan:
            stamps, vals, frame, lg = decoded[topic]
            out.append(Series(t_ns=stamps, values=vals[name], topic=topic, msgtype=mt,
                              field=name, log_ns=lg, path=str(path), frame_id=frame,
                              notes=list(check.notes)))
        return out
    finally:
        reader.close()


def read_series(path: str | Path, topic: str, field: str = 'accel.linear.x') -> Series:
    """Read one scalar field of one topic, stamped with the header stamps.

    Parameters
    ----------
    path : str or Path
        rosbag2 directory (MCAP or sqlite3), ``.mcap`` file or ROS 1 ``.bag``.
    topic : str
        E.g. ``'/floor/accel'``.
    field : str
        Dotted field (see module docstring); default fore-and-aft acceleration
        ``accel.linear.x`` (m/s^2, positive forward), an alias for Imu's
        ``linear_acceleration.x``.

    Returns
    -------
    Series
        Every sample as recorded (bad ones counted, not dropped).

    Raises
    ------
    BagError
        See :func:`read_many`.
    """
    return read_many(path, [(topic, field)])[0]


def read_metadata(path: str | Path) -> dict[str, Any]:
    """Return the ``custom_data`` of a rosbag2 bag, values JSON-decoded where they parse.

    Read from ``metadata.yaml`` itself, so a bag whose MCAP file is cut short still shows it.

    Parameters
    ----------
    path : str or Path
        rosbag2 directory (anything else has no custom data: ``{}``).

    Returns
    -------
    dict
        Key -> value ({} when the bag has none).

    Raises
    ------
    BagError
        ``metadata.yaml`` exists but cannot be parsed (names the file and the fix).
    """
    from seat_twin.bags.storage import read_metadata_yaml

    p = Path(path)
    if not p.is_dir():
        return {}
    info = read_metadata_yaml(p)
    custom = (info or {}).get('custom_data') or {}
    out: dict[str, Any] = {}
    for k, v in custom.items():
        try:
            out[str(k)] = json.loads(v)
        except (TypeError, ValueError):
            out[str(k)] = v
    return out


def _utc(ns: int) -> str:
    """``ns`` since the epoch as ``2026-01-01 00:00:00.000000000 UTC``."""
    sec, frac = divmod(int(ns), 1_000_000_000)
    return (datetime.fromtimestamp(sec, tz=timezone.utc).strftime('%Y-%m-%d %H:%M:%S')
            + f'.{frac:09d} UTC')


def _header_stamps(reader, msgtype: str, raws: list[bytes]) -> np.ndarray | None:
    """Header stamps [ns] of messages of one type; None when the type has no header."""
    if not raws:
        return np.zeros(0, np.int64)
    mt = normalize_msgtype(msgtype)
    if mt in LAYOUTS:
        try:
            res = decode(raws, mt, [], ros1=not reader.is2)
        except Exception:  # noqa: BLE001 - fall back to rosbags
            res = None
        if res is not None:
            return res[0]
    try:
        first = reader.deserialize(raws[0], msgtype)
    except Exception:  # noqa: BLE001 - type unknown to the typestore
        return None
    stamp = getattr(getattr(first, 'header', None), 'stamp', None)
    if stamp is None:
        return None
    out = np.empty(len(raws), dtype=np.int64)
    for k, raw in enumerate(raws):
        st = reader.deserialize(raw, msgtype).header.stamp
        out[k] = int(st.sec) * 1_000_000_000 + int(st.nanosec)
    return out


def _intervals(t: np.ndarray, gap_factor: float) -> dict[str, Any]:
    """Return rate (the one estimator, ``fit_rate``), gaps and order problems of stamps."""
    d = np.diff(t)
    try:
        rate = fit_rate(t).fs_hz
    except SignalError:   # fewer than two increasing stamps
        rate = math.nan
    gaps = np.flatnonzero(d > gap_factor * 1e9 / rate) if math.isfinite(rate) else \
        np.zeros(0, int)
    return {
        'rate_hz': rate,
        'gaps': int(gaps.size),
        'max_gap_s': float(d.max()) * 1e-9 if d.size else 0.0,
        'first_gap_at_s': float(t[gaps[0]] - t[0]) * 1e-9 if gaps.size else None,
        'backwards': int(np.count_nonzero(d < 0)),
        'repeated': int(np.count_nonzero(d == 0)),
    }


def _receive_rate_hz(log_ns: np.ndarray) -> float:
    """Return 1 / median positive interval of the receive (log) times [Hz].

    How often messages arrived, not the sample rate; nan with fewer than two distinct times.
    """
    d = np.diff(log_ns)
    d = d[d > 0]
    return 1e9 / float(np.median(d)) if d.size else math.nan


def bag_info(path: str | Path, gap_factor: float = 2.0) -> dict[str, Any]:
    """Summarise a bag as ``ros2 bag info`` does, plus rates and gaps from header stamps.

    Parameters
    ----------
    path : str or Path
        rosbag2 directory, ``.mcap`` or ROS 1 ``.bag``.
    gap_factor : float
        A gap is an interval between consecutive stamps longer than ``gap_factor`` sample
        periods.

    Returns
    -------
    dict
        ``path``, ``files`` (list of {``name``, ``bytes``}), ``bytes`` (total), ``storage``
        (storage id: mcap, sqlite3, ros1), ``ros_distro``, ``start_ns``, ``end_ns``,
        ``start_utc``, ``end_utc``, ``duration_s`` (log times, as ``ros2 bag info``),
        ``message_count``, ``metadata`` (custom data), ``notes`` (warnings about the bag),
        ``recovered`` (None, or what was recovered from a cut MCAP file) and ``topics``: per
        topic ``topic``, ``type``, ``count``, ``serialization_format``, ``stamp_source``
        (``'header'``, or ``'log'`` for types without a header: then the rate and gaps below
        are of the log times), ``rate_hz`` (:func:`seat_twin.bags.rate.fit_rate` of the stamps),
        ``duration_s``,
        ``gaps``, ``max_gap_s``, ``first_gap_at_s``, ``backwards``, ``repeated`` (stamp
        intervals < 0 and == 0) and ``receive_rate_hz`` (1 / median interval of the log times).

    Raises
    ------
    BagError
        Missing path, or nothing readable (names the file and the fix).
    """
    from seat_twin.bags.storage import open_bag

    if not (math.isfinite(gap_factor) and gap_factor > 1.0):
        raise ParameterError(f'gap factor must be > 1, got {gap_factor}', quantity='gap_factor')
    reader, check = open_bag(path)
    try:
        logs: dict[str, list[int]] = {}
        raws: dict[str, list[bytes]] = {}
        types = _connection_types(reader)
        fmts: dict[str, set[str]] = {}
        for c in reader.connections:
            logs.setdefault(c.topic, [])
            raws.setdefault(c.topic, [])
            ext = getattr(c, 'ext', None)
            fmt = getattr(ext, 'serialization_format', None) or ('ros1' if not reader.is2
                                                                 else '?')
            fmts.setdefault(c.topic, set()).add(fmt)
        try:
            for conn, log_ns, raw in reader.messages():
                logs[conn.topic].append(log_ns)
                raws[conn.topic].append(raw)
        except Exception as exc:
            raise BagError(f'bag {str(path)!r} could not be read to the end: '
                           f'{type(exc).__name__}: {exc} (malformed or truncated file; '
                           f'seat-twin bag repair {path} OUT copies what can be '
                           'read)') from exc
        topics = []
        all_t = []
        for topic in sorted(logs):
            lt = np.asarray(logs[topic], dtype=np.int64)
            all_t.append(lt)
            typ = ','.join(sorted(types[topic]))
            stamps = _header_stamps(reader, typ, raws[topic]) if len(types[topic]) == 1 \
                else None
            raws[topic] = []
            src = 'header' if stamps is not None else 'log'
            t = stamps if stamps is not None else lt
            iv = _intervals(t, gap_factor)
            topics.append({
                'topic': topic, 'type': typ, 'count': int(lt.size),
                'serialization_format': ','.join(sorted(fmts[topic])),
                'stamp_source': src, **iv,
                'duration_s': float(t.max() - t.min()) * 1e-9 if t.size else 0.0,
                'receive_rate_hz': _receive_rate_hz(lt),
            })
        distro = getattr(reader, 'ros_distro', None)
    finally:
        reader.close()
    cat = np.concatenate(all_t) if all_t else np.zeros(0, np.int64)
    start = int(cat.min()) if cat.size else 0
    end = int(cat.max()) if cat.size else 0
    try:
        meta = read_metadata(path)
    except BagError:
        meta = {}           # unparseable metadata.yaml: check.notes says so
    if distro is None and Path(path).is_dir():
        from seat_twin.bags.storage import read_metadata_yaml
        try:
            distro = (read_metadata_yaml(Path(path)) or {}).get('ros_distro')
        except BagError:
            distro = None
    return {
        'path': str(path),
        'files': [{'name': n, 'bytes': b} for n, b in check.files],
        'bytes': int(sum(b for _n, b in check.files)),
        'storage': check.storage_id,
        'ros_distro': distro or '',
        'start_ns': start,
        'end_ns': end,
        'start_utc': _utc(start) if cat.size else '',
        'end_utc': _utc(end) if cat.size else '',
        'duration_s': (end - start) * 1e-9,
        'message_count': int(cat.size),
        'metadata': meta,
        'notes': list(check.notes),
        'recovered': check.recovered,
        'metadata_consistent': check.metadata_consistent,
        'topics': topics,
    }


def resample(series: Sequence[Series], fs_hz: float, *, max_denominator: int = 1000
             ) -> tuple[np.ndarray, list[np.ndarray], dict[str, Any]]:
    """Resample channels sampled on one uniform clock to ``fs_hz`` (polyphase FIR).

    ``scipy.signal.resample_poly`` with the rational ratio ``fs_hz / fs`` (its default Kaiser
    window anti-aliasing filter). Upsampling adds no content above the original Nyquist
    frequency ``fs / 2``: the result says so in ``info['band_limit_hz']``.

    Parameters
    ----------
    series : sequence of Series
        Channels of one topic (same stamps), uniformly sampled (intervals within 5 % of the
        median) with finite values.
    fs_hz : float
        Target rate [Hz].
    max_denominator : int
        Largest denominator of the rational rate ratio.

    Returns
    -------
    (t_ns, values, info)
        (M,) int64 stamps ``t0 + k / fs_hz``, one (M,) float64 array per series, and
        ``{'fs_in_hz', 'fs_out_hz', 'up', 'down', 'band_limit_hz', 'method'}``.

    Raises
    ------
    ParameterError
        ``fs_hz`` not positive or the ratio not rational within ``max_denominator``.
    SignalError
        Non-finite values, stamps not strictly increasing or not uniform, or channels on
        different stamps (names the topic and sample).
    """
    from fractions import Fraction

    from scipy.signal import resample_poly

    if not series:
        raise SignalError('resample: no channel given')
    if not (math.isfinite(fs_hz) and fs_hz > 0):
        raise ParameterError(f'resample rate must be > 0 Hz, got {fs_hz}', quantity='resample')
    s0 = series[0]
    for s in series:
        s.validate(min_samples=2)
        if s.t_ns.shape != s0.t_ns.shape or np.any(s.t_ns != s0.t_ns):
            raise SignalError(f'{s.path}: {s.topic} {s.field} is not on the stamps of '
                              f'{s0.field}; resample one clock at a time')
    med = float(np.median(np.diff(s0.t_ns)))
    check_uniform_stamps(s0.t_ns, med, f'{s0.path}: topic {s0.topic!r}', 'resampling')
    fs_in = 1e9 / med
    ratio = Fraction(fs_hz / fs_in).limit_denominator(max_denominator)
    if ratio == 0 or abs(float(ratio) * fs_in - fs_hz) > 1e-6 * fs_hz:
        raise ParameterError(f'resample: {fs_hz:g} Hz / {fs_in:.6g} Hz is not a ratio of '
                             f'integers up to {max_denominator}', quantity='resample')
    up, down = ratio.numerator, ratio.denominator
    vals = [resample_poly(s.values, up, down) for s in series]
    m = vals[0].size
    t = s0.t_ns[0] + np.round(np.arange(m) * (1e9 / fs_hz)).astype(np.int64)
    info = {'fs_in_hz': fs_in, 'fs_out_hz': float(fs_hz), 'up': up, 'down': down,
            'band_limit_hz': min(fs_in, fs_hz) / 2.0,
            'method': f'scipy.signal.resample_poly(x, {up}, {down}) (Kaiser window FIR)'}
    return t, vals, info


# --------------------------------------------------------------------------------- writing
def _doubles_for(msgtype: str, values: np.ndarray) -> np.ndarray:
    mt = normalize_msgtype(msgtype)
    layout = LAYOUTS[mt]
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = np.column_stack([v, np.zeros_like(v), np.zeros_like(v)])
    if v.ndim != 2 or v.shape[1] != 3:
        raise SignalError(f'{mt}: values must be (N,) or (N, 3), got shape {v.shape}')
    out = np.zeros((v.shape[0], len(layout)))
    start = layout.index(_WRITE_VECTOR[mt] + '.x')
    out[:, start:start + 3] = v
    if mt == IMU:
        out[:, layout.index('orientation.w')] = 1.0
        # REP 145: covariance[0] = -1 marks orientation / angular velocity as not provided
        out[:, layout.index('orientation_covariance[0]')] = -1.0
        out[:, layout.index('angular_velocity_covariance[0]')] = -1.0
    return out


def write_bag(path: str | Path,
              channels: Mapping[str, tuple[str, np.ndarray, np.ndarray]],
              metadata: Mapping[str, Any] | None = None,
              *, frame_id: str = 'floor', compress: bool = True) -> Path:
    """Write a rosbag2 directory (version 9, MCAP storage, zstd chunk compression).

    Parameters
    ----------
    path : str or Path
        Directory to create; must not exist.
    channels : mapping
        topic -> (msgtype, t_ns, values[, log_ns]). ``t_ns`` (N,) int64 header stamps;
        ``log_ns`` (N,) non-decreasing log (receive) times, default the running maximum of
        ``t_ns`` (so stamps that go backwards stay in their order when read); ``values``
        (N,) (x only) or (N, 3) (x, y, z) in SI units, written to ``accel.linear``
        (AccelStamped), ``linear_acceleration`` (Imu), ``vector`` (Vector3Stamped) or
        ``wrench.force`` (WrenchStamped).
    metadata : mapping, optional
        Stored as rosbag2 ``custom_data`` in ``metadata.yaml`` (non-string values
        JSON-encoded); :func:`read_metadata` / ``seat-twin bag info`` show it.
    frame_id : str
        Header frame_id of every message.
    compress : bool
        zstd-compress MCAP chunks (``CompressionMode.STORAGE``).

    Returns
    -------
    Path
        ``Path(path)``.

    Raises
    ------
    BagError
        ``path`` exists or writing fails.
    SignalError
        Bad arrays.
    """
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    p = Path(path)
    if p.exists():
        raise BagError(f'bag {str(p)!r} exists already; expected a new path (not overwriting)')
    prepared = []
    for topic, spec in channels.items():
        msgtype, t_ns, values = spec[:3]
        mt = normalize_msgtype(msgtype)
        if mt not in LAYOUTS:
            raise BagError(f'write_bag: topic {topic!r} type {msgtype!r} not supported; '
                           f'expected one of {list(SUPPORTED_TYPES)}')
        t = np.asarray(t_ns, dtype=np.int64)
        buf = encode(mt, t, _doubles_for(mt, values), frame_id)
        if buf.shape[0] != t.shape[0]:
            raise SignalError(f'write_bag: topic {topic!r}: {t.shape[0]} stamps, '
                              f'{buf.shape[0]} values')
        log = np.maximum.accumulate(t) if len(spec) < 4 or spec[3] is None else \
            np.asarray(spec[3], dtype=np.int64)
        if log.shape != t.shape or np.any(np.diff(log) < 0):
            raise SignalError(f'write_bag: topic {topic!r}: log times must be ({t.size},) and '
                              'non-decreasing')
        prepared.append((topic, mt, log, buf))
    store = _typestore()
    writer = Writer(p, version=9, storage_plugin=StoragePlugin.MCAP)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    for k, v in (metadata or {}).items():
        writer.set_custom_data(str(k), v if isinstance(v, str) else json.dumps(v))
    try:
        with writer:
            conns = [(writer.add_connection(topic, mt, typestore=store), t, buf)
                     for topic, mt, t, buf in prepared]
            # interleave all channels in log-time order
            events = []
            for ci, (_c, t, _b) in enumerate(conns):
                events.append(np.column_stack([t, np.full(t.shape, ci), np.arange(t.size)]))
            if events:
                ev = np.concatenate(events)
                ev = ev[np.lexsort((ev[:, 1], ev[:, 0]))]
                mvs = [memoryview(b.tobytes()) for _c, _t, b in conns]
                lens = [b.shape[1] for _c, _t, b in conns]
                cobj = [c for c, _t, _b in conns]
                write = writer.write
                for tt, ci, k in ev.tolist():
                    L = lens[ci]
                    write(cobj[ci], tt, mvs[ci][k * L:(k + 1) * L])
    except Exception as exc:
        if isinstance(exc, (BagError, SignalError)):
            raise
        raise BagError(f'bag {str(p)!r} could not be written: {type(exc).__name__}: {exc}') from exc
    return p


def write_series(path: str | Path, topic: str, msgtype: str, t_ns: np.ndarray,
                 values: np.ndarray, metadata: Mapping[str, Any] | None = None) -> Path:
    """Write one channel: :func:`write_bag` with ``{topic: (msgtype, t_ns, values)}``."""
    return write_bag(path, {topic: (msgtype, t_ns, values)}, metadata)


__all__ = [
    'ACCEL_STAMPED', 'IMU', 'VECTOR3_STAMPED', 'WRENCH_STAMPED', 'SUPPORTED_TYPES',
    'Series', 'read_series', 'read_many', 'read_metadata', 'bag_info', 'bag_topics',
    'open_reader',
    'write_bag', 'write_series', 'resolve_field', 'normalize_msgtype', 'resample',
]
