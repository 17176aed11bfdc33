"""GMAT's random numbers: ``SetSeed(n)``, ``rand()``, ``randn()``.

GMAT (``src/gmatutil/util/RandomNumber.cpp``) draws from a ``std::mt19937`` seeded by ``SetSeed``
(from ``std::random_device`` otherwise); ``rand()`` is ``std::uniform_real_distribution<>(0, 1)``
and ``randn()`` a fresh ``std::normal_distribution<double>(0, 1)`` per call. This module repeats
those algorithms as the GNU C++ library implements them (``generate_canonical`` from two 32-bit
words; Marsaglia's polar method returning the second deviate of the pair and discarding the
saved one), so a seeded script draws the same numbers as GMAT built with GCC
(``tests/interp/test_gmat_builtins.py`` compares with g++'s output).
"""
from __future__ import annotations

import math
import secrets


class MT19937:
    """The 32-bit Mersenne Twister (Matsumoto and Nishimura 1998), seeded like ``std::mt19937::seed``."""

    def __init__(self, seed: int) -> None:
        self.seed(seed)

    def seed(self, seed: int) -> None:
        mt = [0] * 624
        mt[0] = seed & 0xFFFFFFFF
        for i in range(1, 624):
            mt[i] = (1812433253 * (mt[i - 1] ^ (mt[i - 1] >> 30)) + i) & 0xFFFFFFFF
        self._mt, self._i = mt, 624

    def _twist(self) -> None:
        mt = self._mt
        for i in range(624):
            y = (mt[i] & 0x80000000) | (mt[(i + 1) % 624] & 0x7FFFFFFF)
            mt[i] = mt[(i + 397) % 624] ^ (y >> 1) ^ (0x9908B0DF if y & 1 else 0)
        self._i = 0

    def next32(self) -> int:
        if self._i >= 624:
            self._twist()
        y = self._mt[self._i]
        self._i += 1
        y ^= y >> 11
        y ^= (y << 7) & 0x9D2C5680
        y ^= (y << 15) & 0xEFC60000
        return y ^ (y >> 18)


class GmatRandom:
    """The run's generator; ``SetSeed`` re-seeds it."""

    def __init__(self, seed: int | None = None) -> None:
        self._mt = MT19937(secrets.randbits(32) if seed is None else seed)

    def set_seed(self, seed: float) -> None:
        self._mt.seed(int(seed) & 0xFFFFFFFF)  # GMAT passes an UnsignedInt

    def _canonical(self) -> float:
        lo = float(self._mt.next32())
        s = lo + float(self._mt.next32()) * 4294967296.0
        u = s / 18446744073709551616.0
        return u if u < 1.0 else math.nextafter(1.0, 0.0)

    def uniform(self) -> float:
        u = self._canonical()
        while u == 1.0:  # RandomNumber::Uniform redraws 1.0
            u = self._canonical()
        return u

    def gaussian(self) -> float:
        while True:
            x = 2.0 * self._canonical() - 1.0
            y = 2.0 * self._canonical() - 1.0
            r2 = x * x + y * y
            if 0.0 < r2 <= 1.0:
                return y * math.sqrt(-2.0 * math.log(r2) / r2)
