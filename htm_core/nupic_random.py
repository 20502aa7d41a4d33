"""nupic.core's random number generator (``nupic::Random``, nupic.core 0.4.x).

NuPIC drew every random choice of the detector NAB scored (RDSE buckets, the Spatial
Pooler's potential pools and initial permanences, the backtracking TM's new-segment cell and
synapse sample) from this generator.  Reproducing NuPIC's *draws*, not only its rules, needs
the same stream; this module is that stream, written from the generator's description in
nupic.core ``src/nupic/utils/Random.{hpp,cpp}`` (facts only, no code copied):

* State: 31 unsigned 32-bit words, a front index ``f`` (3 at start) and a rear index ``r``
  (0).  Seeding (BSD ``random()``'s): ``s[0] = seed mod (2^32 - 1)``, then
  ``s[i] = 16807 s[i-1] mod (2^31 - 1)`` (Schrage's method), then 310 draws are discarded.
* One raw draw: ``s[f] = (s[f] + s[r]) mod (2^32 - 1)``, output ``s[f] >> 1`` (31 bits);
  then ``f`` and ``r`` advance, wrapping at 31.
* ``uint32_below(m)``: raw draws above ``M - M mod m`` (``M = 2^32 - 1``) are redrawn; the
  result is ``draw mod m``.
* ``real64()``: two raw draws ``lo, hi``; ``(lo | hi << 32) mod 2^48``, times ``2^-48``.
* ``sample(population, k)``: selection sampling in population order -- element ``i`` is
  taken when ``uint32_below(N - i) < k - taken`` (so the sample keeps population order).
* ``shuffle(a)``: for each position ``p`` from the front, swap it with ``p + uint32_below(
  n_left)``.

The state is a flat ``uint32[33]`` array (31 words, then ``f``, ``r``) so numba kernels can
draw from it; :class:`NupicRandom` is the Python-side handle.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ['NupicRandom', 'seeded_state', 'raw_draw', 'uint32_below', 'real64',
           'sample_into', 'shuffle_in_place', 'STATE_SIZE']

_WORDS = 31                     # state words
_SEPARATION = 3                 # initial front index
_M32 = 0xFFFFFFFF               # nupic::Random::MAX32 (the modulus of the feedback sum)
STATE_SIZE = _WORDS + 2         # words, front index, rear index


def seeded_state(seed: int) -> np.ndarray:
    """The generator's ``uint32[33]`` state for ``seed`` (1 <= seed < 2^64), as
    ``nupic::Random(seed)`` sets it up (the 310 discarded draws included)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f'seed must be an integer, got {seed!r}')
    seed = int(seed)
    if not 1 <= seed < 2 ** 64:
        raise ValueError(f'seed must be in [1, 2^64), got {seed} (nupic::Random treats 0 as '
                         '"seed from the clock")')
    st = np.zeros(STATE_SIZE, np.uint32)
    word = seed % _M32
    st[0] = word
    for i in range(1, _WORDS):
        quot, rem = divmod(word, 127773)          # 2^31 - 1 = 127773 * 16807 + 2836
        test = 16807 * rem - 2836 * quot
        word = (test + (2147483647 if test < 0 else 0)) % _M32
        st[i] = word
    st[_WORDS] = _SEPARATION
    st[_WORDS + 1] = 0
    _discard(st, 10 * _WORDS)
    return st


@njit(cache=True)
def raw_draw(st):
    """One 31-bit draw (``RandomImpl::getUInt32``); advances ``st`` (uint32[33])."""
    f = np.int64(st[31])
    r = np.int64(st[32])
    word = (np.uint64(st[f]) + np.uint64(st[r])) % np.uint64(0xFFFFFFFF)
    st[f] = np.uint32(word)
    out = np.int64(word >> np.uint64(1)) & 0x7FFFFFFF
    f += 1
    if f >= 31:
        f = 0
        r += 1
    else:
        r += 1
        if r >= 31:
            r = 0
    st[31] = np.uint32(f)
    st[32] = np.uint32(r)
    return out


@njit(cache=True)
def _discard(st, count):
    for _ in range(count):
        raw_draw(st)


@njit(cache=True)
def uint32_below(st, bound):
    """Uniform integer in ``[0, bound)``, ``0 < bound < 2^32`` (``Random::getUInt32(max)``)."""
    m32 = np.int64(0xFFFFFFFF)
    smax = m32 - m32 % np.int64(bound)
    while True:
        draw = raw_draw(st)
        if draw <= smax:
            return draw % np.int64(bound)


@njit(cache=True)
def real64(st):
    """Uniform float64 in ``[0, 1)`` with 48 random bits (``Random::getReal64``)."""
    lo = raw_draw(st)
    hi = raw_draw(st)
    value = lo | ((hi & 0xFFFF) << 32)          # (lo | hi << 32) mod 2^48; never rejected
    return np.float64(value) * (1.0 / 281474976710656.0)


@njit(cache=True)
def sample_into(st, population, out):
    """Fill ``out`` (length k <= len(population)) with k elements of ``population`` chosen
    by selection sampling, in population order (``Random::sample``)."""
    n = population.shape[0]
    k = out.shape[0]
    taken = 0
    if k == 0:
        return
    for i in range(n):
        if uint32_below(st, n - i) < k - taken:
            out[taken] = population[i]
            taken += 1
            if taken == k:
                return


@njit(cache=True)
def shuffle_in_place(st, arr):
    """Shuffle ``arr`` in place (``Random::shuffle``: front to back, each position swapped
    with a uniform position at or after it)."""
    n = arr.shape[0]
    left = n
    for p in range(n):
        j = p + uint32_below(st, left)
        tmp = arr[p]
        arr[p] = arr[j]
        arr[j] = tmp
        left -= 1


class NupicRandom:
    """A handle on one nupic.core generator stream.

    ``NupicRandom(seed)`` or ``NupicRandom(state=array)``; ``state`` is the live
    ``uint32[33]`` array (kernels may draw from it directly).
    """

    def __init__(self, seed: int = None, state=None):
        if (seed is None) == (state is None):
            raise ValueError('give exactly one of seed and state')
        if state is not None:
            st = np.asarray(state)
            if st.shape != (STATE_SIZE,) or st.dtype != np.uint32:
                raise ValueError(f'nupic random state: expected uint32 ({STATE_SIZE},), got '
                                 f'{st.dtype} {st.shape}')
            if st[_WORDS] >= _WORDS or st[_WORDS + 1] >= _WORDS:
                raise ValueError(f'nupic random state: indices {int(st[_WORDS])}, '
                                 f'{int(st[_WORDS + 1])} out of range [0, {_WORDS})')
            self.state = st.copy()
        else:
            self.state = seeded_state(seed)

    def uint32(self, bound: int) -> int:
        """Uniform integer in ``[0, bound)``."""
        bound = int(bound)
        if not 0 < bound < 2 ** 32:
            raise ValueError(f'bound must be in (0, 2^32), got {bound}')
        return int(uint32_below(self.state, bound))

    def real64(self) -> float:
        """Uniform float in ``[0, 1)``."""
        return float(real64(self.state))

    def sample(self, population, k: int) -> np.ndarray:
        """``k`` elements of the 1-D array ``population`` (selection sampling, in order)."""
        pop = np.ascontiguousarray(population)
        if pop.ndim != 1:
            raise ValueError(f'population must be 1-D, got shape {pop.shape}')
        if not 0 <= int(k) <= pop.shape[0]:
            raise ValueError(f'cannot sample {k} of {pop.shape[0]}')
        out = np.empty(int(k), pop.dtype)
        sample_into(self.state, pop, out)
        return out

    def shuffle(self, arr: np.ndarray) -> None:
        """Shuffle the 1-D array ``arr`` in place."""
        if arr.ndim != 1:
            raise ValueError(f'can only shuffle a 1-D array, got shape {arr.shape}')
        shuffle_in_place(self.state, arr)
