r"""The batched measurement noise of Section 2.8.1: a counter-based stream, drawn inside the kernels.

A run's noise at step k depends on (campaign seed, global run index, k) only, so it does not
depend on chunking, workers or block placement.  Each draw is the splitmix64 finaliser of
``key + (counter + 1) * golden`` (:func:`run_keys` gives the per-run keys):

* :func:`noise_box`: every component sigma (u - 1/2), u uniform in (0, 1) (the box reading, the
  default).  Step k uses counters 4 k .. 4 k + 3; each 64-bit draw gives two components, from its
  high and its low 32 bits (n_q from the first two draws, n_w from the third and the high half of
  the fourth), so u = (m + 1/2) 2^-32 with m a uniform 32-bit integer: the component's resolution
  is sigma 2^-32.
* :func:`noise_sample`: n_q uniform in the ball sigma_q B^4 and n_w in sigma_w B^3 (the ball
  reading; counters 12 k .. 12 k + 11, one uniform with 53 bits each).

Everything is written without libm calls or integer-to-float conversions that AVX2 lacks, so
that the kernels' run loop stays vectorised.  The box components are built from their bits (the
32-bit integer placed in the mantissa of a double in [1, 2)): no multiplication and no
conversion, and half the splitmix64 draws of one draw per component.  Against one 53-bit draw
per component it took the box kernel from 0.45x to 0.55x of the noise-free kernel's rate (both
kernels in one process, one thread, 1,024 PD+ runs of 3,000 steps, best of 15 interleaved).
:func:`noise_stream` and :func:`noise_stream_box` draw the same samples as arrays (for tests,
and to feed a single-run simulation the noise of a batched run).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import ir
from numba import njit, types, uint64
from numba.extending import intrinsic

__all__ = ["run_keys", "noise_sample", "noise_box", "noise_stream", "noise_stream_box"]

_GOLDEN = 0x9E3779B97F4A7C15


@njit(inline="always")
def _mix64(z):
    z = (z ^ (z >> uint64(30))) * uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> uint64(27))) * uint64(0x94D049BB133111EB)
    return z ^ (z >> uint64(31))


@njit(inline="always")
def _u01(key, counter):
    """Uniform in (0, 1) from (run key, counter): splitmix64 of key + (counter + 1) * golden."""
    z = _mix64(key + (counter + uint64(1)) * uint64(_GOLDEN))
    # float(z >> 11) exactly, as 2^26 a + b from two int32 halves: AVX2 has no vector
    # uint64 -> double conversion, so float(z >> 11) was done lane by lane with scalar
    # extracts; int32 -> double is one vector instruction (both parts and the sum are exact)
    v = z >> uint64(11)
    a = numba.int32(v >> uint64(26))
    b = numba.int32(v & uint64(0x3FFFFFF))
    return ((float(a) * 67108864.0 + float(b)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def run_keys(seed, runs):
    """Per-run stream keys from the campaign seed and the global run indices (uint64)."""
    out = np.empty(runs.shape[0], dtype=np.uint64)
    s = _mix64(uint64(seed) * uint64(_GOLDEN) + uint64(0x632BE59BD9B4E019))
    for i in range(runs.shape[0]):
        out[i] = _mix64(s ^ _mix64(uint64(runs[i]) + uint64(_GOLDEN)))
    return out


# Taylor coefficients of sin and cos on |t| <= pi/4 (through t^17 and t^18: truncation
# below 1e-19, so the result is within a few ulp of the correctly rounded value)
_SIN_C = tuple((-1.0) ** j / math.factorial(2 * j + 1) for j in range(9))
_COS_C = tuple((-1.0) ** j / math.factorial(2 * j) for j in range(10))


@njit(inline="always")
def _sincos2pi(u):
    """(sin 2 pi u, cos 2 pi u) for u in [0, 1), without libm calls (so the run loop vectorises).

    Exact reduction to the octant: r = u - round(u), x = 4 r, q = round(x), f = x - q
    (all exact in binary), t = f pi/2 in [-pi/4, pi/4]; Taylor polynomials in t^2; then
    the quadrant q mod 4 rotates (sin t, cos t) by q pi/2 with selects, not branches.
    Within 1 ulp of long-double references (tested: 2.3e-16).
    """
    r = u - math.floor(u + 0.5)
    x = 4.0 * r
    q = math.floor(x + 0.5)
    t = (x - q) * (0.5 * math.pi)
    t2 = t * t
    sp = _SIN_C[8]
    for j in range(7, -1, -1):
        sp = sp * t2 + _SIN_C[j]
    sn = sp * t
    cs = _COS_C[9]
    for j in range(8, -1, -1):
        cs = cs * t2 + _COS_C[j]
    m = int(q) & 3
    swap = (m & 1) == 1
    s_base = cs if swap else sn
    c_base = sn if swap else cs
    s_out = -s_base if (m >> 1) == 1 else s_base
    c_out = -c_base if ((m + 1) >> 1) & 1 == 1 else c_base
    return s_out, c_out


@njit(inline="always")
def noise_sample(key, k, sq, sw):
    """Section 2.8.1 noise of step k: n_q uniform in sq B^4, n_w uniform in sw B^3.

    Exact constructions without logarithms, powers or libm calls (sin/cos by
    :func:`_sincos2pi`, so the run loop vectorises): the direction on S^3 is
    Shoemake's uniform quaternion (sqrt(1-u) sin 2 pi v, sqrt(1-u) cos 2 pi v,
    sqrt(u) sin 2 pi w, sqrt(u) cos 2 pi w); on S^2 it is (rho cos 2 pi v, rho sin 2 pi v, z)
    with z = 2u - 1, rho = sqrt(1 - z^2) (Archimedes); the radius is sigma times the
    maximum of dim uniforms (CDF r^dim, as uniform in the ball needs).  Counters
    12 k .. 12 k + 11 of the run's stream.  (Same distribution as
    :func:`toolbox.sim.noise.uniform_ball`, a different stream.)
    """
    c = uint64(k) * uint64(12)
    u = _u01(key, c)
    sa, ca = _sincos2pi(_u01(key, c + uint64(1)))
    sb, cb = _sincos2pi(_u01(key, c + uint64(2)))
    rq = sq * max(max(_u01(key, c + uint64(3)), _u01(key, c + uint64(4))),
                  max(_u01(key, c + uint64(5)), _u01(key, c + uint64(6))))
    s1 = rq * math.sqrt(1.0 - u)
    s2 = rq * math.sqrt(u)
    z = 2.0 * _u01(key, c + uint64(7)) - 1.0
    sp, cp = _sincos2pi(_u01(key, c + uint64(8)))
    rw = sw * max(max(_u01(key, c + uint64(9)), _u01(key, c + uint64(10))), _u01(key, c + uint64(11)))
    rho = rw * math.sqrt(max(1.0 - z * z, 0.0))
    return (s1 * sa, s1 * ca, s2 * sb, s2 * cb, rho * cp, rho * sp, rw * z)


@intrinsic
def _as_float(typingctx, i):
    """The float64 whose bits are this 64-bit integer (a bit cast: no instruction, or one move)."""
    if not isinstance(i, types.Integer) or i.bitwidth != 64:
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(i), codegen


#: the bits of 1.0 (exponent 0, mantissa 0)
_ONE = 0x3FF0000000000000
#: 2^-33: (1 + m 2^-32) - 3/2 + 2^-33 = (m + 1/2) 2^-32 - 1/2, exactly
_HALF_ULP32 = 2.0**-33


@njit(inline="always")
def _halves(key, counter):
    """Both 32-bit halves m of splitmix64(key + (counter + 1) golden), each as (m + 1/2) 2^-32 - 1/2.

    The half goes into the top 32 bits of the mantissa of a double in [1, 2), 1 + m 2^-32 exactly;
    subtracting 3/2 and adding 2^-33 is exact (every value lies on the 2^-33 grid in (-1/2, 1/2)),
    so this equals ``(float(m) + 0.5) * 2**-32 - 0.5`` bit for bit (tested), without the conversion.
    """
    z = _mix64(key + (counter + uint64(1)) * uint64(_GOLDEN))
    hi = _as_float(((z >> uint64(32)) << uint64(20)) | uint64(_ONE))
    lo = _as_float(((z & uint64(0xFFFFFFFF)) << uint64(20)) | uint64(_ONE))
    return (hi - 1.5) + _HALF_ULP32, (lo - 1.5) + _HALF_ULP32


@njit(inline="always")
def noise_box(key, k, sq, sw):
    """Box noise of step k (Section 2.8.1, box reading): each component sigma v with v = u - 1/2,
    u = (m + 1/2) 2^-32 uniform in (0, 1), so |n_i| < sigma/2.  Counters 4 k .. 4 k + 3 of the run's
    stream: n_q from the halves of the first two draws, n_w from the third and the fourth's high half."""
    c = uint64(k) * uint64(4)
    a0, a1 = _halves(key, c)
    a2, a3 = _halves(key, c + uint64(1))
    b0, b1 = _halves(key, c + uint64(2))
    b2, _ = _halves(key, c + uint64(3))
    return (sq * a0, sq * a1, sq * a2, sq * a3, sw * b0, sw * b1, sw * b2)


@njit(cache=True)
def _stream(keys, n, sq, sw, box):
    out = np.empty((keys.shape[0], n, 7))
    for i in range(keys.shape[0]):
        for k in range(n):
            s = noise_box(keys[i], k, sq, sw) if box else noise_sample(keys[i], k, sq, sw)
            for m in range(7):
                out[i, k, m] = s[m]
    return out


def noise_stream_box(keys, n, sq, sw):
    """The batched box noise of runs with these keys for steps 0..n-1, shape (runs, n, 7)."""
    return _stream(keys, n, sq, sw, True)


def noise_stream(keys, n, sq, sw):
    """The batched ball noise of runs with these keys for steps 0..n-1, shape (runs, n, 7) (for tests/inspection)."""
    return _stream(keys, n, sq, sw, False)
