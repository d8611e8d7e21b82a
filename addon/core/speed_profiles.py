"""Speed profiles: plain objects mapping time to distance travelled, vectorized.

Every profile runs from time ``start`` over ``duration`` and travels ``length`` (both
may be infinite for an open-ended constant speed). Before ``start`` the distance is 0,
after the end it is ``length`` (the motion rests): ``distance``, ``speed`` and
``acceleration`` take any finite times (NaN or infinity raise ``ValueError``) and
return arrays of the times' shape. Units are yours: distance per time unit (per frame,
per second).

``path_distance`` turns a profile's distance into a distance along a path (start
offset, reverse, modulo the length on cyclic paths, an error or clamping on open ones);
``parameters_at_times`` goes on to the curve parameters through an ``ArcLengthTable``.
"""

from __future__ import annotations

import math

import numpy as np

from .validation import as_increasing, as_parameters

__all__ = [
    "ConstantSpeed",
    "EaseInOut",
    "KeyedSpeed",
    "SpeedProfile",
    "parameters_at_times",
    "path_distance",
]

RAMPS = ("sine", "quintic", "linear")


def _positive(value, name: str, allow_inf: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


class SpeedProfile:
    """Base: ``start``, ``duration``, ``length``; subclasses define the motion on
    local time u = time - start in [0, duration] via ``_distance``, ``_speed``, ``_accel``."""

    start: float = 0.0
    duration: float
    length: float

    @property
    def end(self) -> float:
        """Time at which the motion ends (start + duration)."""
        return self.start + self.duration

    def _local(self, time) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = as_parameters(time, "time") - self.start
        return np.clip(u, 0.0, self.duration), u < 0.0, u > self.duration

    def distance(self, time) -> np.ndarray:
        """Distance travelled at each time, shape time.shape, in [0, length]."""
        u, before, after = self._local(time)
        d = self._distance(u)
        d = np.where(before, 0.0, d)
        return np.where(after, self.length, d)

    def speed(self, time) -> np.ndarray:
        """d distance / d time at each time (0 before the start and after the end)."""
        u, before, after = self._local(time)
        return np.where(before | after, 0.0, self._speed(u))

    def acceleration(self, time) -> np.ndarray:
        """d speed / d time at each time (0 outside the motion)."""
        u, before, after = self._local(time)
        return np.where(before | after, 0.0, self._accel(u))

    def __repr__(self) -> str:
        return f"<{type(self).__name__}: length {self.length:g} over {self.duration:g} from {self.start:g}>"


class ConstantSpeed(SpeedProfile):
    """Constant speed. Give two of ``speed``, ``duration`` and ``length`` (or all three,
    consistent), or the speed alone for an open-ended motion (duration and length inf).

    speed : distance per time unit, > 0. duration : > 0. length : > 0.
    """

    def __init__(self, speed=None, duration=None, length=None, start: float = 0.0):
        given = {k: v for k, v in (("speed", speed), ("duration", duration), ("length", length)) if v is not None}
        vals = {k: _positive(v, k) for k, v in given.items()}
        if set(vals) == {"speed"}:
            vals["duration"] = vals["length"] = math.inf
        elif set(vals) == {"speed", "duration"}:
            vals["length"] = vals["speed"] * vals["duration"]
        elif set(vals) == {"speed", "length"}:
            vals["duration"] = vals["length"] / vals["speed"]
        elif set(vals) == {"duration", "length"}:
            vals["speed"] = vals["length"] / vals["duration"]
        elif len(vals) == 3:
            if not math.isclose(vals["speed"] * vals["duration"], vals["length"], rel_tol=1e-12):
                raise ValueError(
                    f"speed {vals['speed']} times duration {vals['duration']} is not length {vals['length']}: "
                    "give only two of them"
                )
        else:
            raise ValueError("ConstantSpeed needs the speed, or two of speed, duration and length")
        self.speed_value = vals["speed"]
        self.duration = vals["duration"]
        self.length = vals["length"]
        self.start = float(as_parameters(start, "start"))

    def _distance(self, u):
        return self.speed_value * u

    def _speed(self, u):
        return np.full_like(u, self.speed_value)

    def _accel(self, u):
        return np.zeros_like(u)


def _sine(x):
    return 0.5 * (1.0 - np.cos(np.pi * x))


def _sine_integral(x):
    return 0.5 * x - np.sin(np.pi * x) / (2.0 * np.pi)


def _sine_slope(x):
    return 0.5 * np.pi * np.sin(np.pi * x)


def _quintic(x):
    return x**3 * (10.0 - 15.0 * x + 6.0 * x * x)


def _quintic_integral(x):
    return x**4 * (2.5 - 3.0 * x + x * x)


def _quintic_slope(x):
    return 30.0 * x * x * (1.0 - x) ** 2


def _linear(x):
    return x


def _linear_integral(x):
    return 0.5 * x * x


def _linear_slope(x):
    return np.ones_like(x)


# module-level functions, not lambdas: a profile pickles (multiprocessing) and deep-copies
_RAMP_FUNCTIONS = {
    "sine": (_sine, _sine_integral, _sine_slope),  # acceleration continuous, zero at the phase ends
    "quintic": (_quintic, _quintic_integral, _quintic_slope),  # acceleration and jerk continuous too
    "linear": (_linear, _linear_integral, _linear_slope),  # constant acceleration: it jumps at the ends
}


def _ramp(kind: str):
    """Velocity ramp g(x) from 0 to 1 on x in [0, 1], its integral G (G(1) = 1/2) and g'."""
    if kind not in _RAMP_FUNCTIONS:
        raise ValueError(f"ramp must be one of {RAMPS}, got {kind!r}")
    return _RAMP_FUNCTIONS[kind]


class EaseInOut(SpeedProfile):
    """Accelerate from rest, cruise, decelerate to rest: ``length`` over ``duration``.

    ease_in, ease_out : lengths in time of the acceleration and deceleration phases
        (>= 0, together at most ``duration``; ease_out defaults to ease_in).
    ramp : velocity shape in each phase: "sine" (default: acceleration continuous and
        zero at the phase ends, peak jerk pi^2/2 * v / T_phase^2), "quintic" (jerk
        continuous too), or "linear" (constant acceleration).
    The cruise speed is length / (duration - (ease_in + ease_out) / 2).
    """

    def __init__(self, length, duration, ease_in=0.0, ease_out=None, ramp: str = "sine", start: float = 0.0):
        self.length = _positive(length, "length")
        self.duration = _positive(duration, "duration")
        ease_out = ease_in if ease_out is None else ease_out
        ti, to = float(ease_in), float(ease_out)
        if not (math.isfinite(ti) and math.isfinite(to) and ti >= 0 and to >= 0):
            raise ValueError(f"ease_in and ease_out must be finite and >= 0, got {ease_in!r}, {ease_out!r}")
        if ti + to > self.duration * (1 + 1e-12):
            raise ValueError(
                f"ease_in ({ti:g}) and ease_out ({to:g}) together last longer than the duration ({self.duration:g}); "
                "shorten them"
            )
        scale = min(1.0, self.duration / (ti + to)) if ti + to > 0 else 1.0
        self.ease_in, self.ease_out = ti * scale, to * scale
        self.ramp = ramp
        self._g, self._G, self._dg = _ramp(ramp)
        self.cruise_speed = self.length / (self.duration - 0.5 * (self.ease_in + self.ease_out))
        self.start = float(as_parameters(start, "start"))

    def _phases(self, u):
        ti, to, T = self.ease_in, self.ease_out, self.duration
        with np.errstate(invalid="ignore", divide="ignore"):
            xi = np.clip(u / ti, 0.0, 1.0) if ti > 0 else np.ones_like(u)
            xo = np.clip((T - u) / to, 0.0, 1.0) if to > 0 else np.ones_like(u)
        return u < ti, u > T - to, xi, xo

    def _distance(self, u):
        v, ti, to = self.cruise_speed, self.ease_in, self.ease_out
        acc, dec, xi, xo = self._phases(u)
        d = np.where(dec, self.length - v * to * self._G(xo), v * (u - 0.5 * ti))
        return np.where(acc, v * ti * self._G(xi), d)

    def _speed(self, u):
        acc, dec, xi, xo = self._phases(u)
        return self.cruise_speed * np.where(acc, self._g(xi), np.where(dec, self._g(xo), 1.0))

    def _accel(self, u):
        v, ti, to = self.cruise_speed, self.ease_in, self.ease_out
        acc, dec, xi, xo = self._phases(u)
        ai = v / ti if ti > 0 else 0.0
        ao = v / to if to > 0 else 0.0
        return np.where(acc, ai * self._dg(xi), np.where(dec, -ao * self._dg(xo), 0.0))


def pchip_tangents(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Shape-preserving (Fritsch-Carlson, as scipy's PCHIP) tangents at the keys.

    The cubic Hermite through the keys with these tangents is monotone on every interval,
    so it never leaves the range of the two keys it joins (never negative when keys are not).
    """
    h = np.diff(times)
    m = np.diff(values) / h
    if values.size == 2:
        return np.array([m[0], m[0]])
    d = np.zeros_like(values)
    w1 = 2 * h[1:] + h[:-1]
    w2 = h[1:] + 2 * h[:-1]
    same = m[:-1] * m[1:] > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        inner = (w1 + w2) / (w1 / m[:-1] + w2 / m[1:])
    d[1:-1] = np.where(same, inner, 0.0)

    def edge(h0, h1, m0, m1):
        e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
        if np.sign(e) != np.sign(m0):
            return 0.0
        if np.sign(m0) != np.sign(m1) and abs(e) > 3 * abs(m0):
            return 3 * m0
        return e

    d[0] = edge(h[0], h[1], m[0], m[1])
    d[-1] = edge(h[-1], h[-2], m[-1], m[-2])
    return d


def _minimum_on_segments(curve) -> tuple[float, float]:
    """Exact minimum of a scalar polynomial PiecewiseBezier and a time where it occurs."""
    from .bernstein import bernstein_to_monomial

    ctrl = curve.control_points[..., 0]  # (m, p+1)
    p = ctrl.shape[1] - 1
    mono = ctrl @ bernstein_to_monomial(p).T  # (m, p+1) ascending
    cand = [np.zeros((ctrl.shape[0], 1)), np.ones((ctrl.shape[0], 1))]
    if p >= 2:
        der = mono[:, 1:] * np.arange(1, p + 1)  # degree p-1
        lead = der[:, -1]
        safe = np.where(np.abs(lead) > 1e-14 * np.abs(der).max(axis=1).clip(1e-300), lead, np.inf)
        if p == 2:
            roots = -der[:, :1] / safe[:, None]
        else:
            comp = np.zeros((ctrl.shape[0], p - 1, p - 1))
            comp[:, 1:, :-1] = np.eye(p - 2)
            comp[:, :, -1] = -der[:, :-1] / safe[:, None]
            comp = np.nan_to_num(comp, nan=0.0, posinf=0.0, neginf=0.0)
            ev = np.linalg.eigvals(comp)
            roots = np.where(np.abs(ev.imag) < 1e-9, ev.real, 0.0)
        cand.append(np.clip(np.real(roots), 0.0, 1.0))
    u = np.concatenate(cand, axis=1)
    vals = _poly_rows(mono, u)
    i, j = np.unravel_index(np.argmin(vals), vals.shape)
    breaks = curve.breakpoints
    return float(vals[i, j]), float(breaks[i] + u[i, j] * (breaks[i + 1] - breaks[i]))


def _poly_rows(mono: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Row-wise polynomial values: mono (m, k) ascending at u (m, c)."""
    acc = np.zeros_like(u) + mono[:, -1:]
    for k in range(mono.shape[1] - 2, -1, -1):
        acc = acc * u + mono[:, k : k + 1]
    return acc


class KeyedSpeed(SpeedProfile):
    """Speed keyed over time: a scalar spline of speed, integrated exactly to distance.

    times : (n,) strictly increasing key times (n >= 2); the motion runs from times[0]
        to times[-1]. speeds : (n,) speeds at the keys, each >= 0.
    interpolation : "monotone" (default: shape-preserving cubic, as scipy's PCHIP; it
        never dips below the smaller of two neighbouring keys, so never below 0) or
        "linear". For any other spline use ``KeyedSpeed.from_curve``.

    Distance is the exact integral of the speed spline (a cubic integrates to a quartic),
    itself a scalar ``PiecewiseBezier`` (``distance_curve``).
    """

    def __init__(self, times, speeds, interpolation: str = "monotone"):
        from .bezier import Polyline
        from .hermite import Hermite

        t = as_increasing(times, "times")
        v = np.asarray(speeds, dtype=float)
        if t.size < 2:
            raise ValueError(f"KeyedSpeed needs at least 2 keys, got {t.size}")
        if v.shape != t.shape:
            raise ValueError(f"speeds: expected {t.size} values, one per time, got shape {v.shape}")
        if not np.isfinite(v).all():
            raise ValueError("speeds must be finite numbers (found NaN or infinity)")
        if (v < 0).any():
            i = int(np.argmax(v < 0))
            raise ValueError(f"speeds must be >= 0: speeds[{i}] = {v[i]}; to go backwards use reverse on the path")
        if interpolation == "monotone":
            curve = Hermite(v, pchip_tangents(t, v), t)
        elif interpolation == "linear":
            curve = Polyline(v).reparameterized(t)
        else:
            raise ValueError(f"interpolation must be 'monotone' or 'linear', got {interpolation!r}")
        self._init_curve(curve)

    @classmethod
    def from_curve(cls, curve) -> KeyedSpeed:
        """From a scalar polynomial ``PiecewiseBezier`` of speed over time (domain = the
        motion's times). Raises ``ValueError`` if it dips below 0 anywhere (beyond 1e-12 of
        its largest value): the exact minimum of each segment is checked."""
        from .piecewise import PiecewiseBezier

        if not isinstance(curve, PiecewiseBezier) or curve.dim != 1:
            raise ValueError("from_curve needs a scalar PiecewiseBezier (a 1-D curve of speed over time)")
        if curve.is_rational:
            raise ValueError("from_curve needs a polynomial speed curve (rational curves have no exact integral here)")
        if curve.cyclic:
            raise ValueError("from_curve needs an open speed curve over the motion's times")
        low, at = _minimum_on_segments(curve)
        top = float(np.abs(curve.control_points).max())
        if low < -1e-12 * max(top, 1e-300):
            raise ValueError(
                f"the speed curve goes negative (minimum {low:.6g} at time {at:.6g}); a speed must be >= 0: "
                "raise the keys there, or use KeyedSpeed(times, speeds) with monotone interpolation"
            )
        obj = cls.__new__(cls)
        obj._init_curve(curve)
        return obj

    def _init_curve(self, curve) -> None:
        from .piecewise import PiecewiseBezier

        breaks = curve.breakpoints
        b = curve.control_points[..., 0]  # (m, p+1) Bernstein coefficients of speed
        p = b.shape[1] - 1
        h = np.diff(breaks)
        # integral of a degree-p Bernstein polynomial: degree p+1, c_k = h / (p+1) * sum_{j<k} b_j
        local = np.concatenate([np.zeros((b.shape[0], 1)), np.cumsum(b, axis=1)], axis=1) * (h / (p + 1))[:, None]
        offsets = np.concatenate([[0.0], np.cumsum(local[:, -1])[:-1]])
        self.speed_curve = curve
        self.distance_curve = PiecewiseBezier(breaks, (local + offsets[:, None])[..., None], scalar=True)
        self.start = float(breaks[0])
        self.duration = float(breaks[-1] - breaks[0])
        self.length = float(offsets[-1] + local[-1, -1])
        if not self.length > 0:
            raise ValueError("the keyed speed is zero throughout: the motion would not move")

    def scaled_to(self, length: float) -> KeyedSpeed:
        """The same speed shape scaled to travel ``length`` over the same times."""
        from .piecewise import PiecewiseBezier

        k = _positive(length, "length") / self.length

        scaled = PiecewiseBezier(self.speed_curve.breakpoints, self.speed_curve.control_points * k, scalar=True)
        return KeyedSpeed.from_curve(scaled)

    def _distance(self, u):
        return self.distance_curve.evaluate(u + self.start)[..., 0]

    def _speed(self, u):
        return np.maximum(self.speed_curve.evaluate(u + self.start)[..., 0], 0.0)

    def _accel(self, u):
        return self.speed_curve.evaluate_derivative(u + self.start, 1)[..., 0]


# ----------------------------------------------------------------- onto a path
def path_distance(distance, length: float, offset: float = 0.0, reverse: bool = False, cyclic: bool = False,
                  clamp: bool = False) -> np.ndarray:
    """Distance along a path of ``length`` for a profile's ``distance`` travelled.

    offset : where the motion starts, measured along the direction of travel (from the
        path's start, or from its end when ``reverse``).
    reverse : travel from the end towards the start: s = length - offset - distance.
    cyclic : the path is closed: s is taken modulo length, into [0, length).
    clamp : on an open path, hold at the ends instead of raising ``ValueError`` when the
        motion runs past them (a relative excess of 1e-12 is always clamped).
    Returns s with the shape of ``distance``.
    """
    L = float(length)
    if not (math.isfinite(L) and L > 0):
        raise ValueError(f"the path length must be positive and finite, got {length!r}: a zero-length path has no "
                         "distances")
    d = as_parameters(distance, "distance")
    off = float(as_parameters(offset, "offset"))
    s = (L - off - d) if reverse else (off + d)
    if cyclic:
        return np.mod(s, L)
    slack = 1e-12 * L
    if not clamp and s.size and (s.min() < -slack or s.max() > L + slack):
        over = max(float(s.max()) - L, -float(s.min()))
        raise ValueError(
            f"the motion runs {over:.6g} past the {'end' if s.max() > L + slack else 'start'} of the open path "
            f"(length {L:.6g}); shorten the profile or the offset, make the path cyclic, or pass clamp=True to hold"
        )
    return np.clip(s, 0.0, L)


def parameters_at_times(table, profile: SpeedProfile, times, offset: float = 0.0, reverse: bool = False,
                        clamp: bool = False) -> np.ndarray:
    """Curve parameters at ``times`` for a profile on the path of an ``ArcLengthTable``.

    Loops round cyclic paths (``table.cyclic``); on open paths see ``path_distance``.
    """
    s = path_distance(profile.distance(times), table.length, offset, reverse, table.cyclic, clamp)
    return table.t(s)
