"""Arm recordings as arrays: every field of every 20 ms control step of an MCAP bag.

:meth:`ArmRecording.from_bag` reads the joint states, muscle states and stimulus of a bag
(and the guide's actions, where recorded), joins them by header stamp (the bridge stamps the
three messages of one step alike) and keeps the steps that have all three.  Fields are named
as in :mod:`arm_conditioning.fields`.  The rclpy deserialiser is needed to read a bag (it is
imported by :func:`sensorimotor_common.bags.read_decoded`), nothing else of ROS.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sensorimotor_common import topics

from .fields import joint_fields, muscle_fields

__all__ = ['ArmRecording']


def _stamp_ns(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


@dataclass
class ArmRecording:
    """Steps of one arm recording.

    stamps_ns : (T,) int64                 header stamps of the steps (sim time)
    fields : dict name -> (T,) float64     every field (see :mod:`arm_conditioning.fields`)
    hand_active : (T,) bool                the guide's hand pulled the wrist (False if not
                                           recorded)
    knob_command : (T,) float64            the knob angle the guide turned to, rad (NaN if
                                           not recorded)
    dropped : int                          stamps lacking one of the three sensor messages
    source : str                           where it was read from
    predictions : dict or None             the arm HTM's outputs where recorded (topic
                                           /arm/prediction), aligned with the steps: ``raw``,
                                           ``mean3``, ``median5`` (T, H) made at each step,
                                           ``anomaly``, ``learning``, ``recall`` (T,),
                                           ``steps`` (H horizons), ``field``
    """

    stamps_ns: np.ndarray
    fields: dict
    hand_active: np.ndarray
    knob_command: np.ndarray
    dropped: int = 0
    source: str = ''
    meta: dict = field(default_factory=dict)
    predictions: dict = None

    def __len__(self) -> int:
        return int(self.stamps_ns.size)

    @property
    def times(self) -> np.ndarray:
        """Seconds since the first step, (T,)."""
        if not len(self):
            return np.zeros(0)
        return (self.stamps_ns - self.stamps_ns[0]) / 1e9

    @property
    def field_names(self) -> tuple:
        return tuple(sorted(self.fields))

    def column(self, name: str) -> np.ndarray:
        """The (T,) values of one field; ValueError naming the known fields otherwise."""
        if name not in self.fields:
            raise ValueError(f'no field {name!r} in {self.source or "the recording"}; fields: '
                             f'{", ".join(self.field_names)}')
        return self.fields[name]

    def record(self, i: int, names=None) -> dict:
        """Step ``i`` as ``{field: value}`` (all fields, or ``names``)."""
        names = self.field_names if names is None else names
        return {n: float(self.fields[n][i]) for n in names}

    def slice(self, start: int, stop: int) -> 'ArmRecording':
        """Steps ``start .. stop - 1`` as a recording of their own."""
        preds = None if self.predictions is None else {
            k: (v[start:stop] if isinstance(v, np.ndarray) else v)
            for k, v in self.predictions.items()}
        return ArmRecording(self.stamps_ns[start:stop],
                            {k: v[start:stop] for k, v in self.fields.items()},
                            self.hand_active[start:stop], self.knob_command[start:stop],
                            0, self.source, dict(self.meta), preds)

    @classmethod
    def from_bag(cls, path, recover: bool = False) -> 'ArmRecording':
        """Read an arm bag (see module doc).  ValueError when it holds no arm steps."""
        from sensorimotor_common.bags import read_decoded
        wanted = [topics.ARM_JOINT_STATES.path, topics.ARM_MUSCLE_STATES.path,
                  topics.ARM_STIMULUS.path, topics.ARM_GUIDANCE.path,
                  topics.ARM_PREDICTION.path]
        joints, muscles, stimuli, guidance, predictions = {}, {}, {}, {}, {}
        table = {topics.ARM_JOINT_STATES.path: (joints, joint_fields),
                 topics.ARM_MUSCLE_STATES.path: (muscles, muscle_fields),
                 topics.ARM_STIMULUS.path: (stimuli, joint_fields)}
        for topic, msg, _ in read_decoded(str(path), wanted, recover=recover):
            if topic == topics.ARM_GUIDANCE.path:
                guidance[_stamp_ns(msg)] = (bool(msg.hand_active), float(msg.knob_command))
                continue
            if topic == topics.ARM_PREDICTION.path:
                predictions[_stamp_ns(msg)] = msg
                continue
            store, convert = table[topic]
            store[_stamp_ns(msg)] = convert(msg, topic)
        stamps = sorted(set(joints) & set(muscles) & set(stimuli))
        if not stamps:
            raise ValueError(f'{path}: no arm control steps (joint states, muscle states and '
                             'stimulus with the same stamp)')
        everything = set(joints) | set(muscles) | set(stimuli)
        names = sorted(set().union(*(set(joints[s]) | set(muscles[s]) | set(stimuli[s])
                                     for s in stamps[:1])))
        data = {n: np.full(len(stamps), np.nan) for n in names}
        for i, s in enumerate(stamps):
            row = {**joints[s], **muscles[s], **stimuli[s]}
            for n in names:
                data[n][i] = row.get(n, np.nan)
        hand = np.array([guidance.get(s, (False, np.nan))[0] for s in stamps], dtype=bool)
        knob = np.array([guidance.get(s, (False, np.nan))[1] for s in stamps], dtype=float)
        return cls(np.array(stamps, dtype=np.int64), data, hand, knob,
                   dropped=len(everything) - len(stamps), source=str(Path(path)),
                   predictions=_prediction_table(stamps, predictions))


def _prediction_table(stamps: list, msgs: dict):
    """The ArmPrediction messages lined up with the steps (NaN / False where missing;
    ``answered``: the steps that have one)."""
    if not msgs:
        return None
    first = next(iter(msgs.values()))
    H = len(first.steps)
    T = len(stamps)
    table = {'steps': tuple(int(k) for k in first.steps), 'field': str(first.field),
             'raw': np.full((T, H), np.nan), 'mean3': np.full((T, H), np.nan),
             'median5': np.full((T, H), np.nan), 'anomaly': np.full(T, np.nan),
             'learning': np.zeros(T, bool), 'recall': np.zeros(T, bool),
             'answered': np.zeros(T, bool)}
    for i, s in enumerate(stamps):
        m = msgs.get(s)
        if m is None or len(m.value) != H:
            continue
        table['answered'][i] = True
        table['raw'][i], table['mean3'][i], table['median5'][i] = m.value, m.mean3, m.median5
        table['anomaly'][i] = m.anomaly
        table['learning'][i], table['recall'][i] = bool(m.learning), bool(m.recall)
    return table
