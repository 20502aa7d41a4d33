"""Versioned, atomic, pickle-free state files."""
import hashlib
import os

import numpy as np
import pytest

from htm_core.encoders import RandomDistributedScalarEncoder, encoder_from_config
from htm_core.persistence import load_state, read_header, save_state


def digest(path):
    return hashlib.sha256(open(path, 'rb').read()).hexdigest()


def test_round_trip_of_arrays_and_config(tmp_path):
    path = tmp_path / 'm.npz'
    arrays = {'a/x': np.arange(5, dtype=np.int32), 'b': np.linspace(0, 1, 7),
              'flag': np.array([True, False]), 'raw': np.frombuffer(b'abc', np.uint8)}
    save_state(path, 'Thing', 3, {'k': [1, 2], 's': 'text'}, arrays)
    cfg, got = load_state(path, 'Thing', 3)
    assert cfg == {'k': [1, 2], 's': 'text'}
    assert set(got) == set(arrays)
    for k in arrays:
        assert got[k].dtype == arrays[k].dtype and np.array_equal(got[k], arrays[k])
    assert read_header(path)['kind'] == 'Thing'
    assert not [f for f in os.listdir(tmp_path) if f.endswith('.tmp')]     # no leftovers


def test_encoder_state_round_trip_through_file(tmp_path):
    enc = RandomDistributedScalarEncoder(resolution=0.25, seed=9)
    for v in (1.0, 4.0, -2.0):
        enc.encode(v)
    save_state(tmp_path / 'e.npz', 'RDSE', 1, enc.get_config(), enc.get_state())
    cfg, state = load_state(tmp_path / 'e.npz', 'RDSE', 1)
    again = encoder_from_config(cfg, state)
    for v in (0.0, 9.0, -7.5, 1.0):
        assert np.array_equal(enc.encode(v), again.encode(v))


def test_object_arrays_are_refused(tmp_path):
    with pytest.raises(ValueError, match='no pickle'):
        save_state(tmp_path / 'o.npz', 'Thing', 1, {}, {'bad': np.array([{}, 1], dtype=object)})
    assert not os.path.exists(tmp_path / 'o.npz')


@pytest.mark.parametrize('kind, version, match', [('Other', 1, "kind 'Thing'"),
                                                  ('Thing', 2, 'version 1')])
def test_other_kind_or_version_fails_and_file_is_untouched(tmp_path, kind, version, match):
    path = tmp_path / 'm.npz'
    save_state(path, 'Thing', 1, {}, {'x': np.zeros(3)})
    before = digest(path)
    with pytest.raises(ValueError, match=match):
        load_state(path, kind, version)
    assert digest(path) == before


def test_refuses_to_overwrite_other_kind_unless_asked(tmp_path):
    path = tmp_path / 'm.npz'
    save_state(path, 'Thing', 1, {}, {'x': np.zeros(3)})
    before = digest(path)
    with pytest.raises(ValueError, match='refusing to overwrite'):
        save_state(path, 'Thing', 2, {}, {'x': np.ones(3)})
    with pytest.raises(ValueError, match='refusing to overwrite'):
        save_state(path, 'Other', 1, {}, {'x': np.ones(3)})
    assert digest(path) == before
    save_state(path, 'Thing', 1, {}, {'x': np.ones(3)})           # same kind: fine
    assert load_state(path, 'Thing', 1)[1]['x'].tolist() == [1, 1, 1]
    save_state(path, 'Other', 1, {}, {'x': np.full(3, 2.0)}, overwrite=True)
    assert read_header(path)['kind'] == 'Other'


def test_garbage_file_is_refused_and_not_overwritten(tmp_path):
    path = tmp_path / 'junk.npz'
    path.write_bytes(b'this is not a zip file')
    with pytest.raises(ValueError, match='not a readable'):
        load_state(path, 'Thing', 1)
    with pytest.raises(ValueError, match='refusing to overwrite'):
        save_state(path, 'Thing', 1, {}, {'x': np.zeros(1)})
    assert path.read_bytes() == b'this is not a zip file'
    np.savez(tmp_path / 'plain.npz', x=np.zeros(2))                # an npz without header
    with pytest.raises(ValueError, match='no header'):
        load_state(tmp_path / 'plain.npz', 'Thing', 1)
    with pytest.raises(ValueError, match='no such file'):
        load_state(tmp_path / 'missing.npz', 'Thing', 1)


def test_failed_write_keeps_old_file(tmp_path, monkeypatch):
    path = tmp_path / 'm.npz'
    save_state(path, 'Thing', 1, {}, {'x': np.zeros(3)})
    before = digest(path)

    def boom(*a, **k):
        raise OSError('disk full')
    monkeypatch.setattr(np, 'savez', boom)
    with pytest.raises(OSError, match='disk full'):
        save_state(path, 'Thing', 1, {}, {'x': np.ones(3)})
    assert digest(path) == before
    assert not [f for f in os.listdir(tmp_path) if f.endswith('.tmp')]
