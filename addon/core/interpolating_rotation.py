"""The interpolating C2 rotation curve: a cumulative cubic B-spline through the keys.

Knots at the key times (clamped), control rotations solved so the curve passes
through every key at its time, with zero angular acceleration at both ends (the
"natural" cubic spline on the sphere).

The solve is Newton's method in the tangent space of the control rotations (each
moved by c exp(delta), delta a body-frame log) on the misses at the keys (body-frame
logs) and the two end accelerations. Key i sees only controls i, i+1 and i+2, so the
Jacobian is block tridiagonal; its 3 x 3 blocks are exact (the SO(3) Jacobians of exp
and log, every row at once) and the system is solved by block cyclic reduction (log2 n
vectorized passes; densely for a few keys). The start is the Euclidean natural spline
through the keys' cumulative logs, each control placed as an offset from its nearest
key (exact for a motion about one axis). Steps are damped by a trust region and
backtracking. If Newton stalls (wide turns at uneven times), continuation: the keys'
relative turns are scaled by lambda, raised to 1 in steps, each solve started from the
last one's solution. The passes are bounded, so what does not converge raises
``ValueError`` quickly.
"""

from __future__ import annotations

import numpy as np

from .cumulative import CumulativeNURBS, _reverse_cumsum
from .quaternion import conjugate, cumulative_product, exp_vector, log_vector, multiply, rotate
from .rotation_curves import check_keys, relative_logs

__all__ = ["InterpolatingBSpline"]

_MAX_PASSES = 120  # Newton passes in all, continuation included: then give up; fewer for many
_MIN_PASSES = 24  # keys (a pass costs about 1 ms + 6 us per key): 24000 / (n + 180), at least
_WORK = 24_000  # this many. A failure so costs about 0.15 s whatever the number of keys.
_PATIENCE = 10  # passes without halving the largest miss: Newton has stalled
_CONVERGED = 1e-14  # largest miss (radians) of a solve that has converged
_MAX_MOVE = 0.5  # radians (half-angle log): the largest move of a control in one Newton step
_DONE = 2e-15  # residual (radians) at which Newton stops: rounding level
_DENSE = 96  # unknowns at or below which the block system is solved densely


# ------------------------------------------------------------------ linear algebra
def _block_tridiagonal_solve(sub: np.ndarray, diag: np.ndarray, sup: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve A_i x_(i-1) + B_i x_i + C_i x_(i+1) = d_i: blocks (n, k, k), right-hand
    sides (n, k) (or (n, k, r): r of them); ``sub[0]`` and ``sup[-1]`` are ignored.

    Block cyclic reduction: each pass eliminates the odd rows from their even neighbours
    (batched k x k algebra), recursing on the even rows, then recovers the odd ones.
    ``ValueError`` if a pivot block is singular.
    """
    a = sub.copy()
    c = sup.copy()
    a[0] = 0.0
    c[-1] = 0.0
    if rhs.ndim == 3:
        return _cyclic_reduction(a, diag, c, rhs)
    return _cyclic_reduction(a, diag, c, rhs[..., None])[..., 0]


def _cyclic_reduction(a, b, c, d):
    n, k = b.shape[0], b.shape[1]
    if n <= 3 or n * k <= _DENSE:  # a dense solve: cheaper than the passes for a few rows
        dense = np.zeros((n, k, n, k))
        i = np.arange(n)
        dense[i, :, i, :] = b
        dense[i[1:], :, i[:-1], :] = a[1:]
        dense[i[:-1], :, i[1:], :] = c[:-1]
        dense = dense.reshape(n * k, n * k)
        try:
            x = np.linalg.solve(dense, d.reshape(n * k, -1))
        except np.linalg.LinAlgError:
            raise ValueError("the C2 rotation curve's linear system is singular") from None
        return x.reshape(d.shape)
    if n % 2 == 0:  # pad with an identity row so that both ends are even rows
        a = np.concatenate([a, np.zeros((1, k, k))])
        b = np.concatenate([b, np.eye(k)[None]])
        c = np.concatenate([c, np.zeros((1, k, k))])
        d = np.concatenate([d, np.zeros((1,) + d.shape[1:])])
        return _cyclic_reduction(a, b, c, d)[:n]
    odd = np.arange(1, n, 2)
    even = np.arange(0, n, 2)
    with np.errstate(all="ignore"):
        inv = np.linalg.inv(b[odd])  # (n//2, k, k)
    if not np.isfinite(inv).all():
        raise ValueError("the C2 rotation curve's linear system is singular")
    alpha = np.zeros((even.size, k, k))
    gamma = np.zeros((even.size, k, k))
    alpha[1:] = -a[even[1:]] @ inv  # row i - 1 = odd[j] for even i = 2 (j + 1)
    gamma[:-1] = -c[even[:-1]] @ inv
    a2 = np.zeros_like(alpha)
    c2 = np.zeros_like(gamma)
    a2[1:] = alpha[1:] @ a[odd]
    c2[:-1] = gamma[:-1] @ c[odd]
    b2 = b[even].copy()
    b2[1:] += alpha[1:] @ c[odd]
    b2[:-1] += gamma[:-1] @ a[odd]
    d2 = d[even].copy()
    d2[1:] += alpha[1:] @ d[odd]
    d2[:-1] += gamma[:-1] @ d[odd]
    x = np.empty_like(d)
    x[even] = _cyclic_reduction(a2, b2, c2, d2)
    x[odd] = inv @ (d[odd] - a[odd] @ x[odd - 1] - c[odd] @ x[odd + 1])
    return x


def _branch_log(d: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Logs (..., 3) of quaternions d (either sign), on the branch (theta + k pi) along the
    same axis nearest ``reference``: a step may exceed 180 degrees smoothly."""
    d = np.where(d[..., :1] < 0, -d, d)
    omega = log_vector(d)
    theta = np.linalg.norm(omega, axis=-1)
    safe = theta > 1e-300
    axis = np.where(safe[..., None], omega / np.where(safe, theta, 1.0)[..., None], 0.0)
    k = np.round((np.sum(axis * reference, axis=-1) - theta) / np.pi)
    return axis * (theta + k * np.pi)[..., None]


# ------------------------------------------------------------------------ the curve
class InterpolatingBSpline(CumulativeNURBS):
    """C2 rotation curve through keys (n >= 2, (n, 4)) at increasing times (n,).

    A cumulative cubic B-spline with knots at the key times and natural ends (zero
    angular acceleration at the first and last key). ``tol`` is the largest miss at a
    key (radians) accepted. Converges on keys up to about 120 degrees apart at uneven
    times (continuation when Newton alone stalls); keys that turn close to 180 degrees
    between neighbours are ambiguous. What does not converge raises ``ValueError``
    (quickly: a bounded number of Newton passes) naming the methods that always work:
    "catmull_rom" or "squad" (C1), or "bspline" (C2, approximating).
    """

    def __init__(self, times, quaternions, tol: float = 1e-13):
        t, q = check_keys(times, quaternions, 2)
        self.times, self.quaternions = t, q
        knots = np.concatenate([np.full(4, t[0]), t[1:-1], np.full(4, t[-1])])
        super().__init__(np.concatenate([q[:1], q, q[-1:]]), 3, knots)
        self._rows()
        self._passes_left = int(np.clip(_WORK // (t.size + 180), _MIN_PASSES, _MAX_PASSES))
        ctrl, ref, _ = self._solve_keys(q)
        self._set_controls(ctrl, ref)
        miss = float(self.key_error())
        if not miss <= tol:
            raise ValueError(
                f"the C2 rotation curve did not converge (misses a key by {miss:.3g} rad): neighbouring keys "
                f"turn too far for their timing (largest turn {np.degrees(self._largest_turn()):.0f} degrees); "
                "use the 'catmull_rom' or 'squad' method (C1), 'bspline' (C2, approximating), or add keys in "
                "between"
            )

    # -------------------------------------------------------------- set-up
    def _rows(self) -> None:
        """Basis data of the rows: row r (0..m) sees controls r, r+1, r+2."""
        t = self.times
        m = t.size - 1
        if m > 1:
            first, b = self.basis(t[1:-1], 0, "right")
            cum = _reverse_cumsum(b)  # cumulative values for controls first + 1 .. first + 3
            if not (np.array_equal(first, np.arange(1, m)) and np.abs(cum[:, 2]).max() <= 1e-14):
                raise AssertionError("unexpected basis layout at the key times")
            self._beta = cum[:, :2]
        else:
            self._beta = np.zeros((0, 2))
        # the key nearest where each control acts (its Greville abscissa)
        greville = (self.knots[1:-3] + self.knots[2:-2] + self.knots[3:-1]) / 3
        near = np.clip(np.searchsorted(t, greville), 0, m)
        left = np.clip(near - 1, 0, m)
        self._near = np.where(np.abs(t[left] - greville) < np.abs(t[near] - greville), left, near)
        # end rows in radians, like the misses: half the body acceleration times h^2 / 6
        # (the Euclidean natural row (c0 - 2 c1 + c2) 6 / h^2 rescaled); at a clamped end
        # only two steps carry curvature, and the body acceleration is the sum of their
        # second-derivative weights times the steps (expressed in the end's body frame)
        _, j0 = self._basis(t[:1], 2, "right")
        _, jm = self._basis(t[-1:], 2, "left")
        b0, bm = _reverse_cumsum(j0[2])[0], _reverse_cumsum(jm[2])[0]
        self._end0 = b0[:2] * ((t[1] - t[0]) ** 2 / 6)
        self._endm = bm[1:] * ((t[-1] - t[-2]) ** 2 / 6)
        if abs(b0[2]) > 1e-9 * np.abs(b0).max() or abs(bm[0]) > 1e-9 * np.abs(bm).max():
            raise AssertionError("unexpected basis layout at the ends")

    def _largest_turn(self) -> float:
        return float(2.0 * np.linalg.norm(relative_logs(self.quaternions), axis=-1).max())

    # -------------------------------------------------------------- residual
    def _local(self, c0, c1, c2, ref1, ref2, keys) -> np.ndarray:
        """Residual rows (..., m+1, 3) from the control triples of each row (..., m+1, 4)."""
        w1 = _branch_log(multiply(conjugate(c0), c1), ref1)
        w2 = _branch_log(multiply(conjugate(c1), c2), ref2)
        out = np.empty(w1.shape)
        b0, bm = self._end0, self._endm
        out[..., 0, :] = b0[0] * w1[..., 0, :] + b0[1] * w2[..., 0, :]
        last_w1 = rotate(conjugate(exp_vector(w2[..., -1, :])), w1[..., -1, :])  # in the end's body frame
        out[..., -1, :] = bm[0] * last_w1 + bm[1] * w2[..., -1, :]
        if self._beta.shape[0]:
            inner = slice(1, -1)
            beta = self._beta
            q = multiply(multiply(c0[..., inner, :], exp_vector(beta[:, :1] * w1[..., inner, :])),
                         exp_vector(beta[:, 1:] * w2[..., inner, :]))
            miss = multiply(conjugate(q), keys)
            miss = np.where(miss[..., :1] < 0, -miss, miss)
            out[..., inner, :] = log_vector(miss / np.linalg.norm(miss, axis=-1, keepdims=True))
        return out

    def _residual(self, ctrl: np.ndarray, ref: np.ndarray, keys: np.ndarray) -> np.ndarray:
        """Rows: end acceleration at the start, misses at the inner keys, end acceleration."""
        return self._local(ctrl[:-2], ctrl[1:-1], ctrl[2:], ref[1:-1], ref[2:], keys)

    def _jacobian(self, ctrl, ref, keys) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Blocks (sub, diag, sup), each (m+1, 3, 3): d row r / d (unknown r-1, r, r+1),
        exact, from the SO(3) Jacobians of exp and log (half-angle logs, body frame).

        With steps w_j (phi_j = 2 w_j) and a control move c_j exp(d_j), a step changes by
        dw_j = Jr^-1(phi_j) d_j - Jl^-1(phi_j) d_(j-1). A key row, q = c0 A B with
        A = Exp(beta1 phi1), B = Exp(beta2 phi2), moves in its body frame by
        2 ((AB)^T d0 + B^T Jr(beta1 phi1) beta1 dw1 + Jr(beta2 phi2) beta2 dw2), and its miss
        r = Log(q^-1 key) / 2 by -Jl^-1(2 r) / 2 times that.
        """
        w = self._steps(ctrl, ref)[1:]  # (m+2, 3): w[j] is the step into control j + 1
        phi = 2.0 * w
        jri = _jr_inv(phi)  # (m+2, 3, 3)
        jli = np.swapaxes(jri, -1, -2)
        rows = ctrl.shape[0] - 2
        sub, diag, sup = (np.zeros((rows, 3, 3)) for _ in range(3))
        # row r: steps w[r] (into control r+1) and w[r+1] (into control r+2)
        b0, bm = self._end0, self._endm
        diag[0] = b0[0] * jri[0] - b0[1] * jli[1]
        sup[0] = b0[1] * jri[1]
        w1 = w[rows - 1]
        rb_t = _rotation_matrix(-phi[rows])  # B^T of the last step
        g = bm[1] * np.eye(3) + 2.0 * bm[0] * _skew(rb_t @ w1) @ _jr(phi[rows])
        sub[-1] = -bm[0] * rb_t @ jli[rows - 1]
        diag[-1] = bm[0] * rb_t @ jri[rows - 1] - g @ jli[rows]
        if rows > 2:
            inner = slice(1, rows - 1)
            beta1, beta2 = self._beta[:, 0, None, None], self._beta[:, 1, None, None]
            p1, p2 = phi[1 : rows - 1], phi[2:rows]
            a_t = _rotation_matrix(-self._beta[:, :1] * p1)
            b_t = _rotation_matrix(-self._beta[:, 1:] * p2)
            ja = _jr(self._beta[:, :1] * p1)
            jb = _jr(self._beta[:, 1:] * p2)
            res = self._residual(ctrl, ref, keys)[inner]
            lead = -np.swapaxes(_jr_inv(2.0 * res), -1, -2)  # -Jl^-1(2 r)
            bja = b_t @ ja * beta1
            jbb = jb * beta2
            sub[inner] = lead @ (b_t @ a_t - bja @ jli[1 : rows - 1])
            diag[inner] = lead @ (bja @ jri[1 : rows - 1] - jbb @ jli[2:rows])
            sup[inner] = lead @ (jbb @ jri[2:rows])
        return sub, diag, sup

    # -------------------------------------------------------------- solving
    def _steps(self, ctrl: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Steps omega (m+3, 3) of controls (omega[0] = 0), on the branches nearest ``ref``."""
        w = _branch_log(multiply(conjugate(ctrl[:-1]), ctrl[1:]), ref[1:])
        return np.concatenate([np.zeros((1, 3)), w])

    def _euclidean_start(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Controls and branches from the Euclidean natural spline through the cumulative
        sums of the keys' relative logs (exact when every key turns about one axis)."""
        path = np.concatenate([np.zeros((1, 3)), np.cumsum(relative_logs(keys), axis=0)])
        return self._controls_from_path(keys, path)

    def _controls_from_path(self, keys: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Controls c_0 = keys[0], c_j = c_(j-1) exp(D_j - D_(j-1)), c_(m+2) = keys[-1], from the
        Euclidean natural cubic spline's control points D through ``path`` (m+1, 3)."""
        m = keys.shape[0] - 1
        b0, bm = self._end0, self._endm
        sub, diag, sup = (np.zeros((m + 1, 1, 1)) for _ in range(3))
        rhs = np.zeros((m + 1, 3))  # unknowns D_1 .. D_(m+1); D_0, D_(m+2) are the end points
        # natural start: b0 . (D_1 - D_0, D_2 - D_1) = 0
        diag[0], sup[0], rhs[0] = b0[0] - b0[1], b0[1], b0[0] * path[0]
        # inner keys: D_i + beta1 (D_(i+1) - D_i) + beta2 (D_(i+2) - D_(i+1)) = path_i
        beta = self._beta
        sub[1:m, 0, 0], diag[1:m, 0, 0], sup[1:m, 0, 0] = 1.0 - beta[:, 0], beta[:, 0] - beta[:, 1], beta[:, 1]
        rhs[1:m] = path[1:m]
        # natural end: bm . (D_(m+1) - D_m, D_(m+2) - D_(m+1)) = 0
        sub[m], diag[m], rhs[m] = -bm[0], bm[0] - bm[1], -bm[1] * path[m]
        inner = _block_tridiagonal_solve(sub, diag, sup, rhs[:, None, :])[:, 0, :]
        points = np.concatenate([path[:1], inner, path[-1:]])
        # each control as an offset from its nearest key (no drift along the chain)
        near = self._near
        ctrl = multiply(keys[near], exp_vector(points - path[near]))
        ctrl[0], ctrl[-1] = keys[0], keys[-1]
        return ctrl, self._steps(ctrl, np.concatenate([np.zeros((1, 3)), np.diff(points, axis=0)]))

    def _newton(self, ctrl, ref, keys) -> tuple[np.ndarray, np.ndarray, float]:
        """Damped Newton from (ctrl, ref) while it makes progress (the largest miss halves
        within ``_PATIENCE`` passes) and passes are left; returns controls, branches and the
        largest miss."""
        res = self._residual(ctrl, ref, keys)
        size = float(np.sum(res * res))
        miss = best = float(np.abs(res).max())
        since = 0
        radius = _MAX_MOVE
        while miss > _DONE and self._passes_left > 0 and since < _PATIENCE:
            self._passes_left -= 1
            try:
                sub, diag, sup = self._jacobian(ctrl, ref, keys)
                delta = _block_tridiagonal_solve(sub, diag, sup, -res)
            except (ValueError, np.linalg.LinAlgError):
                break
            if not np.isfinite(delta).all():
                break
            # a trust region: no control moves by more than ``radius`` at once (far from the
            # solution the linear model of wide turns overshoots by whole turns); it doubles
            # after a step taken in full and shrinks to the step the line search accepted
            biggest = float(np.sqrt(np.sum(delta * delta, axis=-1)).max())
            lam = first = min(1.0, radius / biggest) if biggest > 0 else 1.0
            while True:  # backtracking on |F|^2 (Armijo)
                trial = ctrl.copy()
                trial[1:-1] = multiply(ctrl[1:-1], exp_vector(lam * delta))
                trial_ref = self._steps(trial, ref)
                new_res = self._residual(trial, trial_ref, keys)
                new_size = float(np.sum(new_res * new_res))
                if new_size <= (1 - 1e-4 * lam) * size or lam < 1e-3:
                    break
                lam *= 0.5
            if not new_size < size:
                break  # no descent along the Newton direction: stalled
            radius = min(2.0 * radius, 16.0) if lam == first else max(lam * biggest, 1e-3)
            ctrl, ref, res, size = trial, trial_ref, new_res, new_size
            miss = float(np.abs(res).max())
            since = 0 if miss < 0.5 * best else since + 1
            best = min(best, miss)
            if lam * biggest < 1e-15:
                break
        return ctrl, ref, miss

    def _solve_keys(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Newton from the Euclidean start; if it stalls, continuation on the keys' turns
        (lambda from 1/2 up to 1, steps halved on failure, each solve from the last)."""
        ctrl, ref = self._euclidean_start(q)
        ctrl, ref, miss = self._newton(ctrl, ref, q[1:-1])
        if miss <= _CONVERGED:
            return ctrl, ref, miss
        rho = relative_logs(q)
        done_lam, done_ctrl, done_ref = 0.0, None, None
        lam, step = 0.5, 0.5
        while self._passes_left > 0 and step > 1 / 64:
            keys = self._scaled_keys(q, rho, lam)
            if done_ctrl is None:
                start, sref = self._euclidean_start(keys)
            else:
                old_keys = self._scaled_keys(q, rho, done_lam)
                start, sref = self._scaled_controls(done_ctrl, done_ref, old_keys, keys, lam / done_lam)
            c, r, mi = self._newton(start, sref, keys[1:-1])
            if mi <= _CONVERGED:
                if lam == 1.0:
                    return c, r, mi
                done_lam, done_ctrl, done_ref = lam, c, r
                lam = min(1.0, lam + step)
            else:
                step *= 0.5
                lam = done_lam + step if done_lam > 0 else lam * 0.5
        return ctrl, ref, miss

    @staticmethod
    def _scaled_keys(q: np.ndarray, rho: np.ndarray, lam: float) -> np.ndarray:
        return _chain(q[0], exp_vector(lam * rho))

    def _scaled_controls(self, ctrl, ref, old_keys, keys, factor):
        """Controls for new keys: each one's offset from its nearest key scaled by ``factor``."""
        near = self._near
        offset = log_vector(_hemisphere(multiply(conjugate(old_keys[near]), ctrl)))
        out = multiply(keys[near], exp_vector(factor * offset))
        out[0], out[-1] = keys[0], keys[-1]
        return out, self._steps(out, ref * factor)

    # -------------------------------------------------------------- install
    def _set_controls(self, ctrl: np.ndarray, reference: np.ndarray) -> None:
        """Install controls; each step omega_i takes the log branch nearest ``reference``
        (so a step may exceed 180 degrees smoothly) and the control signs follow it."""
        omega = _branch_log(multiply(conjugate(ctrl[:-1]), ctrl[1:]), reference[1:])
        step = exp_vector(omega)
        flip = np.sum(multiply(ctrl[:-1], step) * ctrl[1:], axis=-1) < 0
        sign = np.where(np.concatenate([[False], flip]).cumsum() % 2 == 1, -1.0, 1.0)
        self.control_rotations = ctrl * sign[:, None]
        self._omega = np.concatenate([np.zeros((1, 3)), omega])

    def key_error(self) -> float:
        """Largest angle (radians) between the curve at a key time and the key."""
        d = multiply(conjugate(self(self.times)), self.quaternions)
        return float((2.0 * np.arctan2(np.linalg.norm(d[:, 1:], axis=-1), np.abs(d[:, 0]))).max())


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices (..., 3, 3) of vectors (..., 3)."""
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def _rotation_matrix(x: np.ndarray) -> np.ndarray:
    """Exp of rotation vectors x (..., 3) (full angle) as matrices (..., 3, 3)."""
    theta = np.linalg.norm(x, axis=-1)[..., None, None]
    k = _skew(x)
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    a = np.where(small, 1 - theta**2 / 6, np.sin(t) / t)
    b = np.where(small, 0.5 - theta**2 / 24, (1 - np.cos(t)) / (t * t))
    return np.eye(3) + a * k + b * (k @ k)


def _jr(x: np.ndarray) -> np.ndarray:
    """Right Jacobian of Exp at rotation vectors x (..., 3): I - a K + b K^2."""
    theta = np.linalg.norm(x, axis=-1)[..., None, None]
    k = _skew(x)
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    a = np.where(small, 0.5 - theta**2 / 24, (1 - np.cos(t)) / (t * t))
    b = np.where(small, 1 / 6 - theta**2 / 120, (t - np.sin(t)) / (t**3))
    return np.eye(3) - a * k + b * (k @ k)


def _jr_inv(x: np.ndarray) -> np.ndarray:
    """Inverse right Jacobian (the derivative of Log) at rotation vectors x (..., 3)."""
    theta = np.linalg.norm(x, axis=-1)[..., None, None]
    k = _skew(x)
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(small, 1 / 12 + theta**2 / 720, 1 / (t * t) - (1 + np.cos(t)) / (2 * t * np.sin(t)))
    return np.eye(3) + 0.5 * k + c * (k @ k)


def _hemisphere(q: np.ndarray) -> np.ndarray:
    return np.where(q[..., :1] < 0, -q, q)


def _chain(start: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """start, start s_1, start s_1 s_2, ... (len(steps) + 1, 4): running products on the right."""
    # cumulative_product puts each new factor on the left: run it on the conjugates and conjugate back
    right = cumulative_product(np.concatenate([conjugate(start)[None], conjugate(steps)]))
    return conjugate(right)
