"""nupic.core's generator (htm_core.nupic_random) against the original and a plain reference.

The expected numbers were printed by nupic.core 0.4.10's own ``nupic::Random`` (Random.cpp
built unmodified beside the project, run once; the numbers are facts, no code is copied).
The plain reference below is a second, independent reading of the generator's description.
"""
import numpy as np
import pytest

from htm_core.nupic_random import (NupicRandom, STATE_SIZE, raw_draw, real64, seeded_state,
                                   uint32_below)

# nupic::Random(seed): 8 x getUInt32() and, from a fresh generator, 4 x getReal64()
ORIGINAL_RAW = {
    1956: [2108973445, 1003922628, 2080764699, 1333809478, 2040411817, 1977175450,
           309949592, 119276885],
    1960: [889696819, 252451760, 383714562, 859261317, 1467944023, 650416518, 186555634,
           499122461],
    42: [91716700, 729225899, 1505223544, 930964946, 467588745, 563461275],
}
ORIGINAL_REAL = {
    1956: [0.64362321523505628, 0.3174817575955835, 0.30313835251459764,
           0.020829348232467737],
    1960: [0.10815745771305885, 0.28718703217328567, 0.56845614291918523,
           0.0043494176615652691],
    42: [0.10417207877286216, 0.39774094333139942, 0.73674177351361791,
         0.14421577238643835, 0.18045285225670682, 0.72989182554012189],
}
# Random(42).sample(arange(100), 20); Random(1).sample(arange(100), 20)
ORIGINAL_SAMPLE = {
    42: [0, 1, 4, 8, 10, 12, 16, 17, 29, 30, 36, 41, 66, 81, 82, 83, 85, 90, 92, 98],
    1: [1, 5, 12, 14, 18, 25, 35, 45, 53, 55, 62, 68, 73, 78, 79, 87, 88, 91, 92, 93],
}
# Random(42): shuffle(arange(400)) (first 21: the RDSE's middle bucket), then getUInt32(400)
ORIGINAL_SHUFFLE_42 = [300, 333, 282, 346, 265, 100, 94, 316, 312, 331, 80, 66, 218, 120,
                       171, 235, 149, 361, 314, 41, 119]
ORIGINAL_BELOW_400_AFTER = [80, 69, 288, 385, 238, 236, 175, 356]
ORIGINAL_BELOW_31_1960 = [12, 5, 3, 0, 0, 0, 21, 17]


class PlainNupicRandom:
    """Reference: the generator as plain Python integers."""

    M32 = 2 ** 32 - 1

    def __init__(self, seed):
        s = [seed % self.M32]
        for _ in range(30):
            hi, lo = divmod(s[-1], 127773)
            t = 16807 * lo - 2836 * hi
            s.append((t + 2147483647 if t < 0 else t) % self.M32)
        self.s, self.front, self.rear = s, 3, 0
        for _ in range(310):
            self.raw()

    def raw(self):
        self.s[self.front] = (self.s[self.front] + self.s[self.rear]) % self.M32
        out = self.s[self.front] >> 1
        self.front += 1
        self.rear += 1
        if self.front == 31:
            self.front = 0
        elif self.rear == 31:
            self.rear = 0
        return out

    def below(self, n):
        limit = self.M32 - self.M32 % n
        while True:
            x = self.raw()
            if x <= limit:
                return x % n

    def real(self):
        lo, hi = self.raw(), self.raw()
        return ((lo | hi << 32) % 2 ** 48) / 2.0 ** 48


@pytest.mark.parametrize('seed', sorted(ORIGINAL_RAW))
def test_matches_nupic_core_raw_and_real_draws(seed):
    r = NupicRandom(seed)
    assert [int(raw_draw(r.state)) for _ in ORIGINAL_RAW[seed]] == ORIGINAL_RAW[seed]
    r = NupicRandom(seed)
    assert [r.real64() for _ in ORIGINAL_REAL[seed]] == ORIGINAL_REAL[seed]


@pytest.mark.parametrize('seed', sorted(ORIGINAL_SAMPLE))
def test_matches_nupic_core_sample(seed):
    got = NupicRandom(seed).sample(np.arange(100, dtype=np.uint32), 20)
    assert got.tolist() == ORIGINAL_SAMPLE[seed]


def test_matches_nupic_core_shuffle_and_bounded_draws():
    r = NupicRandom(42)
    a = np.arange(400, dtype=np.uint32)
    r.shuffle(a)
    assert a[:21].tolist() == ORIGINAL_SHUFFLE_42
    assert sorted(a.tolist()) == list(range(400))
    assert [r.uint32(400) for _ in range(8)] == ORIGINAL_BELOW_400_AFTER
    r = NupicRandom(1960)
    assert [r.uint32(31) for _ in range(8)] == ORIGINAL_BELOW_31_1960


@pytest.mark.parametrize('seed', [1, 7, 1956, 2 ** 31 + 5, 2 ** 40 + 3])
def test_fast_generator_matches_plain_reference(seed):
    ref = PlainNupicRandom(seed)
    st = seeded_state(seed)
    bounds = np.random.default_rng(seed % 1000).integers(1, 2 ** 32 - 1, 300)
    for b in bounds:
        assert uint32_below(st, int(b)) == ref.below(int(b))
        assert real64(st) == ref.real()
    for _ in range(3000):
        assert raw_draw(st) == ref.raw()


def test_state_copies_continue_the_stream():
    a = NupicRandom(5)
    a.real64()
    b = NupicRandom(state=a.state)
    assert [a.uint32(1000) for _ in range(50)] == [b.uint32(1000) for _ in range(50)]


def test_bad_arguments_raise():
    for seed in (0, -1, 2 ** 64, 1.5, True):
        with pytest.raises(ValueError):
            NupicRandom(seed)
    with pytest.raises(ValueError):
        NupicRandom()
    with pytest.raises(ValueError):
        NupicRandom(1, state=seeded_state(1))
    with pytest.raises(ValueError, match='uint32'):
        NupicRandom(state=np.zeros(STATE_SIZE, np.int64))
    bad = seeded_state(1)
    bad[31] = 31
    with pytest.raises(ValueError, match='out of range'):
        NupicRandom(state=bad)
    r = NupicRandom(1)
    for bound in (0, 2 ** 32):
        with pytest.raises(ValueError):
            r.uint32(bound)
    with pytest.raises(ValueError):
        r.sample(np.arange(5), 6)
    with pytest.raises(ValueError):
        r.shuffle(np.zeros((2, 2), np.uint32))
