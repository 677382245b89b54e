"""The registry of a run's random streams: one number per purpose, in one place.

Every random draw of a run comes from ``SeedSequence(seed, spawn_key=(stream, *key))`` with ``stream`` one
of :class:`Stream`. Streams never share a spawn key, so adding one here cannot silently collide with
another, and a generation's numbers depend only on the seed, the generation index and the state the
generation starts from: that is what makes serial, pool and resumed runs identical.

=================  =====================  =================================================
stream             key after the stream   draws
=================  =====================  =================================================
``TYPES``          ()                     rover types, a Dirichlet q
``TEST_WORLDS``    ()                     the fixed test worlds
``INIT``           ()                     a learner's initial state (the GA's populations)
``WORLD``          (generation,)          the generation's world
``EVOLVE``         (generation,)          a learner's ask, team formation, a learner's tell
``TEAM``           (generation, team)     one team's counterfactual partners
``NUTS``           (refresh,)             the seed of each pymc NUTS refresh of a selector
``NOISE_TABLE``    ()                     an evolution strategy's shared table of normals
``EXPLORE``        (generation, team)     one episode's action noise (the ``pg`` learner)
=================  =====================  =================================================

Under ``kernel.precision: fast`` a team's partners come instead from a counter-based stream keyed by the
same (seed, ``TEAM``, generation, team), hashed inside numba (:mod:`cfselectors.draws`).

:func:`generator` is called once per team and per episode, and numpy's own ``SeedSequence`` spends most of a
generator's making (about 40 of 50 microseconds) in ``generate_state``'s Python-level loops. So
:func:`generator` derives the same PCG64 state words with :func:`pcg64_state_words`, numpy's SeedSequence
mixing written out in numba, and hands them to ``PCG64`` through a fixed-state seed object: the generator's
numbers are numpy's ``default_rng(SeedSequence(seed, spawn_key=(stream, *key)))``'s bit for bit (tested
against numpy on thousands of seeds and keys), at about a tenth of the cost.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numba import njit
from numpy.random.bit_generator import ISeedSequence

__all__ = ["Stream", "seed_sequence", "generator", "entropy_words", "pcg64_state_words"]


class Stream(IntEnum):
    """First spawn-key entry of each random stream of a run (values are part of the results: never reuse)."""

    TYPES = 0
    TEST_WORLDS = 1
    INIT = 2
    WORLD = 3
    EVOLVE = 4
    TEAM = 5
    NUTS = 6
    NOISE_TABLE = 7
    EXPLORE = 8


def seed_sequence(seed: int, stream: Stream, *key: int) -> np.random.SeedSequence:
    """The seed sequence of one stream of a run (``key`` as in the module's table)."""
    return np.random.SeedSequence(seed, spawn_key=(int(stream), *key))


def generator(seed: int, stream: Stream, *key: int) -> np.random.Generator:
    """A numpy generator on one stream of a run: ``default_rng(seed_sequence(seed, stream, *key))``'s numbers,
    made without numpy's slow ``generate_state`` (module docstring)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise TypeError(f"seed: expected a non-negative integer, got {seed!r}")
    full_key = (int(stream), *key)
    if len(full_key) <= 3 and 0 <= seed < _WORD and 0 <= min(full_key) and max(full_key) < _WORD:
        # every entry one 32-bit word, as a run's streams are: no list building, scalar arguments
        padded = full_key + (0,) * (3 - len(full_key))
        words = _one_word_state(seed, padded[0], padded[1], padded[2], len(full_key))
    else:
        words = pcg64_state_words(entropy_words(seed, full_key))
    return np.random.Generator(np.random.PCG64(_FixedState(words)))


class _FixedState(ISeedSequence):
    """A seed object that hands ``PCG64`` state words already derived (all it asks of a seed sequence). It
    cannot spawn: nothing in a run spawns from a stream's generator, each stream has its own key instead."""

    __slots__ = ("words",)

    def __init__(self, words: np.ndarray):
        self.words = words

    def generate_state(self, n_words: int, dtype=np.uint32) -> np.ndarray:
        if n_words != 4 or np.dtype(dtype) != np.uint64:
            raise ValueError(f"a stream's fixed state holds 4 uint64 words, asked for {n_words} of {np.dtype(dtype)}")
        return self.words.copy()


_WORD = 2**32

# numpy's SeedSequence constants (numpy/random/bit_generator.pyx): a pool of 4 32-bit words
_POOL = 4
_INIT_A = np.uint64(0x43B0D7E5)
_MULT_A = np.uint64(0x931E8875)
_INIT_B = np.uint64(0x8B51F9DD)
_MULT_B = np.uint64(0x58F38DED)
_MIX_L = np.uint64(0xCA01F9DD)
_MIX_R = np.uint64(0x4973F715)
_MASK = np.uint64(0xFFFFFFFF)
_SHIFT = np.uint64(16)


def _int_words(n: int) -> list[int]:
    """A non-negative int as SeedSequence reads it: its 32-bit words, least significant first ([0] for 0)."""
    n = int(n)
    if n < 0:
        raise ValueError(f"seed and stream keys must be non-negative integers, got {n}")
    words = [n & 0xFFFFFFFF]
    n >>= 32
    while n:
        words.append(n & 0xFFFFFFFF)
        n >>= 32
    return words


def entropy_words(seed: int, spawn_key: tuple[int, ...]) -> np.ndarray:
    """The entropy ``SeedSequence(seed, spawn_key=spawn_key)`` mixes, as uint32 words: the seed's words, padded
    with zeros to the pool size when a spawn key follows, then every key entry's words."""
    run = _int_words(seed)
    spawn = [w for k in spawn_key for w in _int_words(k)]
    if spawn and len(run) < _POOL:
        run += [0] * (_POOL - len(run))
    return np.array(run + spawn, dtype=np.uint32)


@njit(cache=True, inline="always")
def _hashmix(value, hash_const):
    """SeedSequence's hashmix: ``(mixed value, next hash constant)``, in 32-bit arithmetic."""
    value = (value ^ hash_const) & _MASK
    hash_const = (hash_const * _MULT_A) & _MASK
    value = (value * hash_const) & _MASK
    value ^= value >> _SHIFT
    return value, hash_const


@njit(cache=True, inline="always")
def _mix(x, y):
    result = ((_MIX_L * x) - (_MIX_R * y)) & _MASK
    result ^= result >> _SHIFT
    return result


@njit(cache=True)
def pcg64_state_words(entropy: np.ndarray) -> np.ndarray:
    """``SeedSequence.generate_state(4, uint64)`` of the sequence whose assembled entropy is ``entropy``
    (uint32 words, :func:`entropy_words`): the four words ``PCG64`` seeds itself from."""
    pool = np.empty(_POOL, dtype=np.uint64)
    h = _INIT_A
    for i in range(_POOL):
        v = np.uint64(entropy[i]) if i < entropy.shape[0] else np.uint64(0)
        pool[i], h = _hashmix(v, h)
    for src in range(_POOL):
        for dst in range(_POOL):
            if src != dst:
                v, h = _hashmix(pool[src], h)
                pool[dst] = _mix(pool[dst], v)
    for src in range(_POOL, entropy.shape[0]):
        for dst in range(_POOL):
            v, h = _hashmix(np.uint64(entropy[src]), h)
            pool[dst] = _mix(pool[dst], v)
    words = np.empty(2 * _POOL, dtype=np.uint32)
    hc = _INIT_B
    for i in range(2 * _POOL):
        v = (pool[i % _POOL] ^ hc) & _MASK
        hc = (hc * _MULT_B) & _MASK
        v = (v * hc) & _MASK
        v ^= v >> _SHIFT
        words[i] = np.uint32(v)
    return words.view(np.uint64)


@njit(cache=True)
def _one_word_state(seed, k0, k1, k2, n_keys):
    """:func:`pcg64_state_words` of ``SeedSequence(seed, spawn_key=(k0, k1, k2)[:n_keys])`` when the seed and
    every key entry are below 2**32 (one word each), so :func:`entropy_words` is the seed, three zeros and the
    key."""
    entropy = np.zeros(_POOL + n_keys, dtype=np.uint32)
    entropy[0] = seed
    keys = (k0, k1, k2)
    for i in range(n_keys):
        entropy[_POOL + i] = keys[i]
    return pcg64_state_words(entropy)
