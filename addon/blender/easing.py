"""Blender's easing interpolations (SINE ... ELASTIC) vectorized, as ``fcurve.evaluate`` computes them.

Blender evaluates an eased F-curve segment with Robert Penner's easing functions
(``BLI_easing_*`` in easing.cc, dispatched per ``Keyframe.easing`` by
``fcurve_eval_keyframes_interpolate`` in fcurve.cc), in float32. ``ease(...)``
reproduces them in numpy float32 in Blender's order of operations; the
transcendental functions (sinf, cosf, powf, asinf) are computed in float64 and
rounded to float32, which is what a correctly rounded libm gives (glibc's float
functions are within an ulp of that). ``ease_slope(...)`` gives d value / d time of
the same functions in float64 (analytic), for arc length and speed.

Interpolation values follow ``Keyframe.interpolation`` (SINE 12, QUAD 9, CUBIC 6,
QUART 10, QUINT 11, EXPO 8, CIRC 5, BACK 3, BOUNCE 4, ELASTIC 7); easing values
``Keyframe.easing`` (AUTO 0, EASE_IN 1, EASE_OUT 2, EASE_IN_OUT 3). AUTO means ease
out for BACK, BOUNCE and ELASTIC, ease in for the others. Needs numpy only.
"""

from __future__ import annotations

import numpy as np

f32 = np.float32

BACK, BOUNCE, CIRC, CUBIC, ELASTIC, EXPO, QUAD, QUART, QUINT, SINE = 3, 4, 5, 6, 7, 8, 9, 10, 11, 12
EASING_TYPES = {"BACK": BACK, "BOUNCE": BOUNCE, "CIRC": CIRC, "CUBIC": CUBIC, "ELASTIC": ELASTIC, "EXPO": EXPO,
                "QUAD": QUAD, "QUART": QUART, "QUINT": QUINT, "SINE": SINE}
AUTO, EASE_IN, EASE_OUT, EASE_IN_OUT = 0, 1, 2, 3
_AUTO_OUT = (BACK, BOUNCE, ELASTIC)  # AUTO easing is ease out for these, ease in for the others

_PI = f32(np.pi)
_HALF_PI = f32(np.pi / 2)
_TWO_PI = f32(2) * _PI
_POW_MIN = f32(0.0009765625)  # 2^-10
_POW_SCALE = f32(1) / (f32(1) - _POW_MIN)
_B = f32(2.75)
_B1, _B2, _B3 = f32(1) / _B, f32(2) / _B, f32(2.5) / _B
_BS1, _BS2, _BS3 = f32(1.5) / _B, f32(2.25) / _B, f32(2.625) / _B
_BK = f32(7.5625)
_LN2 = np.log(2.0)


def _cos(x):
    return np.cos(x.astype(np.float64)).astype(x.dtype)


def _sin(x):
    return np.sin(x.astype(np.float64)).astype(x.dtype)


def _exp2(x):
    return np.exp2(x.astype(np.float64)).astype(x.dtype)


def _asin(x):
    with np.errstate(invalid="ignore"):
        return np.arcsin(x.astype(np.float64)).astype(x.dtype)


def _sqrt(x):
    with np.errstate(invalid="ignore"):
        return np.sqrt(x)


_AUTO_DIRECTION = np.full(16, EASE_IN)
_AUTO_DIRECTION[list(_AUTO_OUT)] = EASE_OUT


def direction(kind: np.ndarray, easing: np.ndarray) -> np.ndarray:
    """The easing Blender applies (EASE_IN, EASE_OUT or EASE_IN_OUT) for each
    (interpolation, easing) pair: AUTO (or an unknown value) becomes the type's default."""
    kind, easing = np.asarray(kind), np.asarray(easing)
    auto = _AUTO_DIRECTION[np.clip(kind, 0, _AUTO_DIRECTION.size - 1)]
    return np.where((easing >= EASE_IN) & (easing <= EASE_IN_OUT), easing, auto)


# ------------------------------------------------------------------ values (float32)
def _power_in(n, t, b, c, d):
    u = t / d
    r = c
    for _ in range(n):
        r = r * u
    return r + b


def _power_out(n, t, b, c, d):
    if n == 2:  # QUAD: -c u (u - 2) + b
        u = t / d
        return -c * u * (u - f32(2)) + b
    w = t / d - f32(1)
    p = w
    for _ in range(n - 1):
        p = p * w
    return (c * (p + f32(1)) if n % 2 else -c * (p - f32(1))) + b


def _power_in_out(n, t, b, c, d):
    w = t / (d / f32(2))
    half = c / f32(2)
    first = half
    for _ in range(n):
        first = first * w
    first = first + b
    if n == 2:  # QUAD: w -= 1; -c/2 (w (w - 2) - 1) + b
        v = w - f32(1)
        second = (-c / f32(2)) * (v * (v - f32(2)) - f32(1)) + b
    else:
        v = w - f32(2)
        p = v
        for _ in range(n - 1):
            p = p * v
        second = (half * (p + f32(2)) if n % 2 else (-c / f32(2)) * (p - f32(2))) + b
    return np.where(w < f32(1), first, second)


def _bounce_out(t, b, c, d):
    u = t / d
    r1 = c * (_BK * u * u) + b
    u2, u3, u4 = u - _BS1, u - _BS2, u - _BS3
    r2 = c * ((_BK * u2) * u2 + f32(0.75)) + b
    r3 = c * ((_BK * u3) * u3 + f32(0.9375)) + b
    r4 = c * ((_BK * u4) * u4 + f32(0.984375)) + b
    return np.where(u < _B1, r1, np.where(u < _B2, r2, np.where(u < _B3, r3, r4)))


def _bounce_in(t, b, c, d):
    return c - _bounce_out(d - t, f32(0), c, d) + b


def _bounce_in_out(t, b, c, d):
    zero = f32(0)
    first = _bounce_in(t * f32(2), zero, c, d) * f32(0.5) + b
    second = _bounce_out(t * f32(2) - d, zero, c, d) * f32(0.5) + c * f32(0.5) + b
    return np.where(t < d / f32(2), first, second)


def _back(e, t, b, c, d, s):
    if e == EASE_IN:
        u = t / d
        return c * u * u * ((s + f32(1)) * u - s) + b
    if e == EASE_OUT:
        w = t / d - f32(1)
        return c * (w * w * ((s + f32(1)) * w + s) + f32(1)) + b
    s = s * f32(1.525)
    w = t / (d / f32(2))
    first = c / f32(2) * (w * w * ((s + f32(1)) * w - s)) + b
    v = w - f32(2)
    second = c / f32(2) * (v * v * ((s + f32(1)) * v + s) + f32(2)) + b
    return np.where(w < f32(1), first, second)


def _circ(e, t, b, c, d):
    one = f32(1)
    if e == EASE_IN:
        u = t / d
        return -c * (_sqrt(one - u * u) - one) + b
    if e == EASE_OUT:
        w = t / d - one
        return c * _sqrt(one - w * w) + b
    w = t / (d / f32(2))
    first = -c / f32(2) * (_sqrt(one - w * w) - one) + b
    v = w - f32(2)
    second = c / f32(2) * (_sqrt(one - v * v) + one) + b
    return np.where(w < one, first, second)


def _expo_in(t, b, c, d):
    r = c * (_exp2(f32(10) * (t / d - f32(1))) - _POW_MIN) * _POW_SCALE + b
    return np.where(t == 0, b, r)


def _expo_out(t, b, c, d):
    r = c * (f32(1) - (_exp2(f32(-10) * t / d) - _POW_MIN) * _POW_SCALE) + b
    return np.where(t == 0, b, r)


def _expo(e, t, b, c, d):
    if e == EASE_IN:
        return _expo_in(t, b, c, d)
    if e == EASE_OUT:
        return _expo_out(t, b, c, d)
    dh, ch = d / f32(2), c / f32(2)
    return np.where(t <= dh, _expo_in(t, b, ch, dh), _expo_out(t - dh, b + ch, ch, dh))


def _sine(e, t, b, c, d):
    if e == EASE_IN:
        return -c * _cos(t / d * _HALF_PI) + c + b
    if e == EASE_OUT:
        return c * _sin(t / d * _HALF_PI) + b
    return -c / f32(2) * (_cos(_PI * t / d) - f32(1)) + b


def _elastic_parts(e, t, c, d, amplitude, period):
    """(w, f, A, s, P) of Blender's elastic easing before its final formula: the shifted
    time w, the blend factor f (``elastic_blend``), amplitude, phase and period; in
    float32 as Blender for float32 arguments, in float64 for float64 ones (slopes)."""
    exact = t.dtype == np.float64
    if e == EASE_IN_OUT:
        w = t / (d / f32(2)) - f32(1)
        default_p = d * (f32(0.3) * f32(1.5))
    else:
        w = t / d
        w = w - f32(1) if e == EASE_IN else -w
        default_p = d * f32(0.3)
    p = np.where(period == 0, default_p, period)
    absc = np.abs(c)
    small = (amplitude == 0) | (amplitude < absc)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_small = p / f32(4)
        s_big = p / (2 * np.pi) * np.arcsin(c / amplitude) if exact else p / _TWO_PI * _asin(c / amplitude)
        # elastic_blend (when the amplitude is below the change)
        ts = np.abs(s_small)
        f0 = np.where(amplitude != 0, f32(1) * (amplitude / absc), f32(0))
        wd = np.abs(w * d)
        ell = wd / ts
        blended = np.where(wd < ts, f0 * ell + (f32(1) - ell), f0)
    f = np.where(small & (c != 0), blended, f32(1)).astype(t.dtype)
    a = np.where(small, c, amplitude)
    s = np.where(small, s_small, s_big)
    return w, f, a, s, p


def _elastic(e, t, b, c, d, amplitude, period):
    w, f, a, s, p = _elastic_parts(e, t, c, d, amplitude, period)
    if e == EASE_IN_OUT:
        neg = w < f32(0)
        f = f * np.where(neg, f32(-0.5), f32(0.5))
        w = np.where(neg, w, -w)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        wave = a * _exp2(f32(10) * w) * _sin((w * d - s) * _TWO_PI / p)
    if e == EASE_IN:
        r = -f * wave + b
    elif e == EASE_OUT:
        r = f * wave + c + b
    else:
        r = np.where(neg, f * wave + b, f * wave + c + b)
    end = (t / d == f32(1)) if e != EASE_IN_OUT else (t / (d / f32(2)) == f32(2))
    return np.where(t == 0, b, np.where(end, b + c, r))


def _one(kind: int, e: int, t, b, c, d, back, amplitude, period):
    if kind == SINE:
        return _sine(e, t, b, c, d)
    if kind in (QUAD, CUBIC, QUART, QUINT):
        n = {QUAD: 2, CUBIC: 3, QUART: 4, QUINT: 5}[kind]
        return (_power_in, _power_out, _power_in_out)[e - 1](n, t, b, c, d)
    if kind == EXPO:
        return _expo(e, t, b, c, d)
    if kind == CIRC:
        return _circ(e, t, b, c, d)
    if kind == BACK:
        return _back(e, t, b, c, d, back)
    if kind == BOUNCE:
        return (_bounce_in, _bounce_out, _bounce_in_out)[e - 1](t, b, c, d)
    if kind == ELASTIC:
        return _elastic(e, t, b, c, d, amplitude, period)
    raise ValueError(f"unknown easing interpolation {kind}")


def _groups(kind: np.ndarray, easing: np.ndarray):
    """(kind, direction, mask) for each pair present."""
    code = kind.astype(np.int64) * 4 + direction(kind, easing)
    if code.size and (code == code[0]).all():
        yield int(code[0]) // 4, int(code[0]) % 4, slice(None)
        return
    for c in np.flatnonzero(np.bincount(code)):
        yield int(c) // 4, int(c) % 4, code == c


def ease(kind, easing, time, begin, change, duration, back, amplitude, period, dtype=f32) -> np.ndarray:
    """Eased values (float32), each as ``BLI_easing_*`` gives them in Blender.

    Every argument is an array of one shape (or broadcasts to it): ``kind`` the
    interpolation value, ``easing`` the easing value, ``time`` the frame minus the
    segment's first key frame, ``begin`` its value, ``change`` the next key's value
    minus it, ``duration`` the frames between them (> 0), and the first key's
    ``back``, ``amplitude`` and ``period``. All arithmetic is float32 as in Blender;
    ``dtype=np.float64`` computes the same formulas in float64 (the curve Blender's
    float32 values lie on).
    """
    kind, easing = np.broadcast_arrays(np.asarray(kind), np.asarray(easing))
    shape = np.broadcast_shapes(kind.shape, np.shape(time))
    kind, easing = np.broadcast_to(kind, shape).ravel(), np.broadcast_to(easing, shape).ravel()
    args = [np.broadcast_to(np.asarray(a, dtype=dtype), shape).ravel()
            for a in (time, begin, change, duration, back, amplitude, period)]
    out = np.zeros(kind.size, dtype)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for k, e, m in _groups(kind, easing):
            out[m] = _one(k, e, *(a[m] for a in args))
    return out.reshape(shape)


# ------------------------------------------------------------------ slopes (float64)
def _power_slope(n, e, u, c):
    """d/du of the power easings (QUAD..QUINT) times c, u = t / d."""
    if e == EASE_IN:
        return c * n * u ** (n - 1)
    if e == EASE_OUT:
        return c * n * (1.0 - u) ** (n - 1)  # c (1 - (1 - u)^n) for every n
    w = 2.0 * u
    return np.where(w < 1.0, c * n * w ** (n - 1), c * n * (2.0 - w) ** (n - 1))  # d/du = (c/2) n ... * 2


def _bounce_out_slope(u, c):
    k = float(_BK) * 2.0
    shift = np.where(u < float(_B1), 0.0, np.where(u < float(_B2), float(_BS1),
                                                   np.where(u < float(_B3), float(_BS2), float(_BS3))))
    return c * k * (u - shift)


def _slope_one(kind, e, t, c, d, back, amplitude, period):
    """d value / d time (float64) for one (kind, easing) group."""
    u = t / d
    if kind == SINE:
        h = np.pi / 2
        if e == EASE_IN:
            g = c * h * np.sin(u * h)
        elif e == EASE_OUT:
            g = c * h * np.cos(u * h)
        else:
            g = c / 2 * np.pi * np.sin(np.pi * u)
        return g / d
    if kind in (QUAD, CUBIC, QUART, QUINT):
        return _power_slope({QUAD: 2, CUBIC: 3, QUART: 4, QUINT: 5}[kind], e, u, c) / d
    if kind == EXPO:
        k = 10.0 * _LN2 * float(_POW_SCALE)
        # (the value at t = 0 is begin, which the formula gives too: pow_min makes it continuous)
        if e == EASE_IN:
            return c * k * np.exp2(10.0 * (u - 1.0)) / d
        if e == EASE_OUT:
            return c * k * np.exp2(-10.0 * u) / d
        dh = d / 2
        first = c / 2 * k * np.exp2(10.0 * (t / dh - 1.0)) / dh
        second = c / 2 * k * np.exp2(-10.0 * (t - dh) / dh) / dh
        return np.where(t <= dh, first, second)
    if kind == CIRC:
        with np.errstate(divide="ignore", invalid="ignore"):
            # 1 - v^2 as (1 - |v|)(1 + |v|) from the time to the singular end: exact near it
            if e == EASE_IN:
                g = c * u / np.sqrt((d - t) / d * (1.0 + u))
            elif e == EASE_OUT:
                w = u - 1.0
                g = -c * w / np.sqrt(u * (1.0 - w))
            else:
                w = 2.0 * u
                v = np.where(w < 1.0, w, w - 2.0)
                g = np.where(w < 1.0, 1.0, -1.0) * c * v / np.sqrt(np.abs(d - 2.0 * t) / d * (1.0 + np.abs(v)))
        return np.where(np.isfinite(g), g, 0.0) / d
    if kind == BACK:
        s = back
        if e == EASE_IN:
            g = c * (3 * (s + 1) * u * u - 2 * s * u)
        elif e == EASE_OUT:
            w = u - 1.0
            g = c * (3 * (s + 1) * w * w + 2 * s * w)
        else:
            s = s * float(f32(1.525))
            w = 2.0 * u
            v = np.where(w < 1.0, w, w - 2.0)
            g = c * (3 * (s + 1) * v * v + np.where(w < 1.0, -2.0, 2.0) * s * v)  # (c/2) (...) * 2
        return g / d
    if kind == BOUNCE:
        if e == EASE_OUT:
            return _bounce_out_slope(u, c) / d
        if e == EASE_IN:
            return _bounce_out_slope(1.0 - u, c) / d
        w = 2.0 * u
        return np.where(w < 1.0, _bounce_out_slope(1.0 - w, c), _bounce_out_slope(w - 1.0, c)) / d
    if kind == ELASTIC:
        return _elastic_slope(e, t, c, d, amplitude, period)
    raise ValueError(f"unknown easing interpolation {kind}")


def _elastic_slope(e, t, c, d, amplitude, period):
    """d value / d time of the elastic easing: v = K f A 2^(10 w) sin((w d - s) 2 pi / P)."""
    a32 = np.asarray(amplitude, dtype=f32)  # Blender's tests on the amplitude, in float32
    c32 = np.asarray(c, dtype=f32)
    w, f, a, s, p = _elastic_parts(e, t, c, d, amplitude, period)
    if e == EASE_IN_OUT:
        neg = w < 0
        k = np.where(neg, -0.5, 0.5)
        sigma = np.where(neg, 2.0 / d, -2.0 / d)  # dw/dt after Blender negates w in the second half
        w = np.where(neg, w, -w)
    else:
        k = -1.0 if e == EASE_IN else 1.0
        sigma = (1.0 / d) if e == EASE_IN else (-1.0 / d)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        small = ((a32 == 0) | (a32 < np.abs(c32))) & (c32 != 0)
        ts = np.abs(p / 4.0)
        f0 = np.where(a32 != 0, amplitude / np.abs(c), 0.0)
        inside = small & (np.abs(w * d) < ts)
        df = np.where(inside, (f0 - 1.0) * d / ts * np.sign(w) * sigma, 0.0)
        ex = np.exp2(10.0 * w)
        theta = (w * d - s) * 2.0 * np.pi / p
        g = k * a * (df * ex * np.sin(theta) + f * ex * 10.0 * _LN2 * sigma * np.sin(theta)
                     + f * ex * np.cos(theta) * 2.0 * np.pi / p * d * sigma)
    return np.where(np.isfinite(g), g, 0.0)


def ease_slope(kind, easing, time, change, duration, back, amplitude, period) -> np.ndarray:
    """d value / d time (float64) of ``ease`` with the same arguments (no ``begin``)."""
    kind, easing = np.broadcast_arrays(np.asarray(kind), np.asarray(easing))
    shape = np.broadcast_shapes(kind.shape, np.shape(time))
    kind, easing = np.broadcast_to(kind, shape).ravel(), np.broadcast_to(easing, shape).ravel()
    args = [np.broadcast_to(np.asarray(a, dtype=float), shape).ravel()
            for a in (time, change, duration, back, amplitude, period)]
    out = np.zeros(kind.size)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for k, e, m in _groups(kind, easing):
            out[m] = _slope_one(k, e, *(a[m] for a in args))
    return out.reshape(shape)


# ------------------------------------------------------------------ kinks
def kinks(kind, easing, change, duration, amplitude, period) -> np.ndarray:
    """Times (m, 7) after each segment's first key (float64, NaN where none) where its
    eased value changes formula: the middle of an EASE_IN_OUT, BOUNCE's bounces, and the
    edge of ELASTIC's blend (amplitude below the change); its slope may jump there.
    Arguments are per segment (m,), as for ``ease``."""
    kind = np.asarray(kind)
    e = direction(kind, easing)
    c, d, a, p = (np.asarray(x, dtype=f32) for x in (change, duration, amplitude, period))
    out = np.full((kind.size, 7), np.nan)
    io = e == EASE_IN_OUT
    out[:, 0] = np.where(io, d / 2.0, np.nan)
    bounce = kind == BOUNCE
    for j, k in enumerate((float(_B1), float(_B2), float(_B3))):
        one_way = np.where(e == EASE_OUT, k, 1.0 - k) * d
        out[:, 1 + j] = np.where(bounce & ~io, one_way, np.where(bounce & io, d * (1.0 - k) / 2.0, np.nan))
        out[:, 4 + j] = np.where(bounce & io, d * (1.0 + k) / 2.0, np.nan)
    p = np.where(p == 0, np.where(io, d * (f32(0.3) * f32(1.5)), d * f32(0.3)), p).astype(float)
    blend = (kind == ELASTIC) & ((a == 0) | (a < np.abs(c))) & (c != 0)
    ts = np.abs(p / 4.0)
    one_way = np.where(e == EASE_IN, d - ts, ts)
    out[:, 1] = np.where(blend, np.where(io, (d - ts) / 2.0, one_way), out[:, 1])
    out[:, 2] = np.where(blend & io, (d + ts) / 2.0, out[:, 2])
    inside = (out > 0) & (out < d[:, None])
    return np.where(inside, out, np.nan)


def singular_times(kind, easing, duration) -> np.ndarray:
    """Times (m,) after each segment's first key (float64, NaN where none) where its eased
    value's slope is infinite, like 1 / sqrt(distance): CIRC's end (ease in), start (ease
    out) or middle (ease in-out, from both sides). Arguments per segment (m,), as for
    ``ease``; a quadrature there needs a change of variable."""
    kind = np.asarray(kind)
    e = direction(kind, easing)
    d = np.asarray(duration, dtype=float)
    at = np.where(e == EASE_IN, d, np.where(e == EASE_OUT, 0.0, 0.5 * d))
    return np.where(kind == CIRC, at, np.nan)
