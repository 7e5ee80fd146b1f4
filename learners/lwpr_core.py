"""LWPR's compiled learning and prediction (numba; ``LWPR`` core="compiled").

The receptive fields of all outputs live in three arrays with a row per output ``d`` and
field ``k`` (a capacity ``K`` per output, of which the first ``counts[d]`` rows are in use;
``n`` inputs), so that one call learns or predicts a whole sample:

- ``mats[n_outputs, K, 7, n, n]``: the distance metric's factor M (upper triangular,
  D = M^T M), D, the learning rates alpha, and per projection ``j`` (row ``j``) the PLS
  statistics SXresYres and SSXres, the projection directions U and the input reductions P;
- ``vecs[n_outputs, K, 12, n]``: the centre c, the weighted input mean, and per projection
  the regression coefficient beta, SSs2, SSYres, the memory terms H and r of the
  leave-one-out gradient, sum_w, the cross-validated error sum sum_e_cv2, n_data, the
  forgetting factor lambda and the last projected input s;
- ``scal[n_outputs, K, 4]``: beta0 (the weighted output mean), sum_e2, trustworthy (0/1)
  and n_reg (the number of projections in use, stored as a float).

``update`` learns one sample: it normalises the input, updates every active field of every
output and adds or prunes fields, all in one call with no allocation per field (the
scratch arrays are made once per call). A field that does not fit in the capacity is left
to Python, which grows the arrays (``pending``). ``predict`` blends the fields of every
output. The rules are the ones written out in ``learners.lwpr``; the numpy code there stays
the reference, and tests/learners/test_lwpr.py checks that both agree. Every expression is
evaluated in the reference's order, so the two differ only where numpy's own reductions
round differently. Compilation is cached on disk (``learners.jit``).
"""

from __future__ import annotations

import math

import numpy as np

from learners.jit import njit

# Planes of ``mats``.
M_, D_, ALPHA, SXY, SSX, U_, P_ = range(7)
N_MATS = 7
# Rows of ``vecs``.
C_, MEAN_X, BETA, SSS2, SSY, H_, R_, SUM_W, SUM_ECV2, N_DATA, LAMBDA, S_ = range(12)
N_VECS = 12
# Columns of ``scal``.
BETA0, SUM_E2, TRUST, NREG = range(4)
N_SCAL = 4
# Entries of ``constants``: the rules' parameters, then w_gen, w_prune, init_alpha, and
# from LOW on the input box's low and high corners and the factor of init_D (row-major).
PENALTY, UPDATE_D, DIAG_ONLY, ADD_THRESHOLD, INIT_S2, INIT_LAMBDA, TAU_LAMBDA, FINAL_LAMBDA = range(
    8
)
N_PARAMS = 8
W_GEN, W_PRUNE, INIT_ALPHA, LOW = range(N_PARAMS, N_PARAMS + 4)
# Rows of the scratch array ``work`` (n + 6 rows of n): the normalised input, the input
# minus a field's centre, minus its mean, the projections, the leave-one-out errors, the
# PLS residual, and from XRES on the residual input of each projection (or the metric's
# gradient).
Z, DX, XMZ, S, ECV, RESIDUAL, XRES = range(7)

#: A field learns from a sample only when its activation exceeds this (library heuristic).
UPDATE_CUTOFF = 0.001
#: ``pending[d]`` when output d needs no new field after ``update``.
NO_FIELD = -2
#: ``update`` returns the fields pruned plus this times the outputs with a pending field.
PENDING = 1 << 20
#: exp(-q / 2) is exactly 0.0 in float64 beyond this q.
Q_UNDERFLOW = 1491.0


def pack_constants(params, w_gen, w_prune, init_alpha, low, high, init_m) -> np.ndarray:
    """The ``constants`` array of ``update`` and ``predict`` (one array: each array a
    compiled function is called with from Python costs about 0.1 us)."""
    head = np.array([w_gen, w_prune, init_alpha], dtype=np.float64)
    return np.concatenate([params, head, low, high, np.ravel(init_m)]).astype(np.float64)


@njit(cache=True)
def normalise(x, constants, z):
    """z = 2 (x - low) / (high - low) - 1, as numpy evaluates it; False (z unfinished) when x
    holds a NaN or an infinity."""
    n = x.size
    for i in range(n):
        if not math.isfinite(x[i]):
            return False
        low, high = constants[LOW + i], constants[LOW + n + i]
        z[i] = 2.0 * (x[i] - low) / (high - low) - 1.0
    return True


@njit(cache=True)
def _update_output(d, y, mats, vecs, scal, n_rfs, constants, q_limit, work, active, weights):
    """One sample's update of every field of one output; returns the largest and second
    largest activations and their fields, (w_max, i_max, w_sec, i_sec) (-1: none).

    ``work`` holds the normalised input (row ``Z``) and the scratch rows; ``active`` and
    ``weights`` (one entry per field) are scratch too.
    The whole update of a field is written out here rather than in helper functions:
    every array a numba function receives costs two atomic reference-count operations per
    call, which were half the time of a sample when each step was a function of its own.

    A field whose q exceeds ``q_limit`` is passed over: its activation is below the update
    cutoff, w_gen / 10 and w_prune, so it neither learns nor can be the field that a new
    one copies, nor one of a pruned pair; the rules read the returned activations only
    above those thresholds.
    """
    n_in = work.shape[1]
    diag_only = constants[DIAG_ONLY] != 0.0
    update_d = constants[UPDATE_D] != 0.0
    penalty = constants[PENALTY]
    w_max, w_sec = 0.0, 0.0
    i_max, i_sec = -1, -1
    n_active = 0
    for k in range(n_rfs):
        # Activation w = exp(-q / 2), q = dx^T D dx, dx = z - c. A diagonal metric's
        # off-diagonal entries are exact zeros (nothing moves them), and adding their zero
        # products changes no sum, so that case skips them.
        for i in range(n_in):
            work[DX, i] = work[Z, i] - vecs[d, k, C_, i]
        q = 0.0
        if diag_only:
            for i in range(n_in):
                q += work[DX, i] * (mats[d, k, D_, i, i] * work[DX, i])
        else:
            for i in range(n_in):
                row = 0.0
                for j in range(n_in):
                    row += mats[d, k, D_, i, j] * work[DX, j]
                q += work[DX, i] * row
        if q > q_limit:
            continue
        w = np.exp(-0.5 * q)
        if w > w_max:
            w_sec, i_sec = w_max, i_max
            w_max, i_max = w, k
        elif w > w_sec:
            w_sec, i_sec = w, k
        if w > UPDATE_CUTOFF:
            active[n_active] = k
            weights[n_active] = w
            n_active += 1
    # The updates, a second pass over the active fields: each changes its own field only,
    # and kept apart from the loop over every field they leave that loop tight.
    for t in range(n_active):
        k = active[t]
        w = weights[t]
        for i in range(n_in):
            work[DX, i] = work[Z, i] - vecs[d, k, C_, i]

        # Means.
        weight_sum = vecs[d, k, SUM_W, 0] * vecs[d, k, LAMBDA, 0]
        inverse = 1.0 / (weight_sum + w)
        for i in range(n_in):
            mean = (weight_sum * vecs[d, k, MEAN_X, i] + w * work[Z, i]) * inverse
            vecs[d, k, MEAN_X, i] = mean
            work[XMZ, i] = work[Z, i] - mean
        scal[d, k, BETA0] = (weight_sum * scal[d, k, BETA0] + w * y) * inverse
        ymz = y - scal[d, k, BETA0]

        # Incremental PLS: the projections with the old U and P, the leave-one-out errors,
        # the statistics and the new U, P and beta.
        n_reg = int(scal[d, k, NREG])
        for i in range(n_in):
            work[RESIDUAL, i] = work[XMZ, i]
        for j in range(n_reg):
            for i in range(n_in):
                work[XRES + j, i] = work[RESIDUAL, i]
            value = 0.0
            for i in range(n_in):
                value += mats[d, k, U_, j, i] * work[RESIDUAL, i]
            work[S, j] = value
            for i in range(n_in):
                work[RESIDUAL, i] -= mats[d, k, P_, j, i] * value
        fitted = 0.0
        for j in range(n_reg):
            fitted += vecs[d, k, BETA, j] * work[S, j]
            vecs[d, k, SUM_W, j] = vecs[d, k, SUM_W, j] * vecs[d, k, LAMBDA, j] + w
            work[ECV, j] = ymz - fitted
        for j in range(n_reg):
            lam = vecs[d, k, LAMBDA, j]
            target = ymz if j == 0 else work[ECV, j - 1]
            slow = 0.9 + 0.1 * lam
            norm = 0.0
            for i in range(n_in):
                value = mats[d, k, SXY, j, i] * slow + w * target * work[XRES + j, i]
                mats[d, k, SXY, j, i] = value
                norm += value * value
            if norm > 1e-24:
                scale = 1.0 / np.sqrt(norm)
                for i in range(n_in):
                    mats[d, k, U_, j, i] = mats[d, k, SXY, j, i] * scale
            vecs[d, k, SSS2, j] = lam * vecs[d, k, SSS2, j] + w * work[S, j] * work[S, j]
            vecs[d, k, SSY, j] = lam * vecs[d, k, SSY, j] + w * target * work[S, j]
            inverse = 1.0 / vecs[d, k, SSS2, j]
            for i in range(n_in):
                mats[d, k, SSX, j, i] = (
                    lam * mats[d, k, SSX, j, i] + w * work[S, j] * work[XRES + j, i]
                )
                mats[d, k, P_, j, i] = mats[d, k, SSX, j, i] * inverse
            vecs[d, k, BETA, j] = vecs[d, k, SSY, j] * inverse
        # The projections with the new U and P (kept in S_ for the metric update).
        for i in range(n_in):
            work[RESIDUAL, i] = work[XMZ, i]
        for j in range(n_reg):
            value = 0.0
            for i in range(n_in):
                value += mats[d, k, U_, j, i] * work[RESIDUAL, i]
            vecs[d, k, S_, j] = value
            for i in range(n_in):
                work[RESIDUAL, i] -= mats[d, k, P_, j, i] * value
        used = n_reg if vecs[d, k, N_DATA, n_reg - 1] > 2.0 * n_in else n_reg - 1
        prediction = 0.0
        for j in range(used):
            prediction += vecs[d, k, BETA, j] * vecs[d, k, S_, j]
        e_cv_used = work[ECV, used - 1] if used > 0 else ymz
        e = ymz - prediction
        if vecs[d, k, N_DATA, 0] * (1.0 - vecs[d, k, LAMBDA, 0]) > 0.1:
            scal[d, k, SUM_E2] = scal[d, k, SUM_E2] * vecs[d, k, LAMBDA, n_reg - 1] + w * e * e
            for j in range(n_reg):
                vecs[d, k, SUM_ECV2, j] = (
                    vecs[d, k, SUM_ECV2, j] * vecs[d, k, LAMBDA, j] + w * work[ECV, j] ** 2
                )
        if vecs[d, k, N_DATA, 0] > 2.0 * n_in:
            scal[d, k, TRUST] = 1.0

        # Distance metric: one gradient step on M against the penalised leave-one-out
        # cost, and the memory terms H and r. Projection j's derivative counts when
        # n_data_j (1 - lambda_0) > 0.1 (nothing here changes n_data or lambda, so the
        # test is repeated where it is needed).
        lam0 = vecs[d, k, LAMBDA, 0]
        if update_d and vecs[d, k, N_DATA, 0] * (1.0 - lam0) > 0.1:
            e_cv_k = e_cv_used
            h = 0.0
            for j in range(n_reg):
                if vecs[d, k, N_DATA, j] * (1.0 - lam0) > 0.1:
                    h += vecs[d, k, S_, j] ** 2 / vecs[d, k, SSS2, j]
            h *= w
            big_w = vecs[d, k, SUM_W, 0]
            if n_reg == 1 or vecs[d, k, N_DATA, n_reg - 1] > 2.0 * n_in:
                big_e = vecs[d, k, SUM_ECV2, n_reg - 1]
            else:
                big_e = vecs[d, k, SUM_ECV2, n_reg - 2]
            transient = min(1.0, (scal[d, k, SUM_E2] / (big_e + 1e-10)) ** 4)
            d_j1_dw = -big_e / big_w + e_cv_k * e_cv_k
            for j in range(n_reg):
                if vecs[d, k, N_DATA, j] * (1.0 - lam0) > 0.1:
                    ps = vecs[d, k, S_, j] / vecs[d, k, SSS2, j]
                    d_j1_dw -= 2.0 * ps * e * vecs[d, k, H_, j] + 2.0 * ps * ps * vecs[d, k, R_, j]
            d_j1_dw /= big_w
            w_over_big_w = w / big_w
            dwdq = -0.5 * w
            largest = 0.0
            if diag_only:
                # Element a's gradient reads M_aa and D_aa only, so each element steps as
                # soon as its gradient is known; D stays diagonal, D_aa = M_aa^2.
                for a in range(n_in):
                    largest = max(largest, abs(mats[d, k, M_, a, a]))
                for a in range(n_in):
                    dq = 2.0 * mats[d, k, M_, a, a] * work[DX, a] * work[DX, a]
                    dj2 = 4.0 * penalty * mats[d, k, D_, a, a] * mats[d, k, M_, a, a]
                    grad = w_over_big_w * dj2 + dq * dwdq * d_j1_dw
                    step = mats[d, k, ALPHA, a, a] * transient * grad
                    if step > 0.1 * largest:
                        mats[d, k, ALPHA, a, a] *= 0.5
                    else:
                        mats[d, k, M_, a, a] -= step
                    mats[d, k, D_, a, a] = mats[d, k, M_, a, a] * mats[d, k, M_, a, a]
            else:
                # dq/dM_ab = 2 dx_b sum_{i>=a} M_ai dx_i (the sum is row a's, whatever b);
                # dJ2/dM_ab = 4 penalty sum_i D_ib M_ai. The gradient goes to the XRES rows,
                # free now.
                for a in range(n_in):
                    row_dq = 0.0
                    for i in range(a, n_in):
                        row_dq += mats[d, k, M_, a, i] * work[DX, i]
                    for b in range(a, n_in):
                        largest = max(largest, abs(mats[d, k, M_, a, b]))
                        dj2 = 0.0
                        for i in range(a, n_in):
                            dj2 += mats[d, k, D_, i, b] * mats[d, k, M_, a, i]
                        dq = row_dq * (2.0 * work[DX, b])
                        dj2 *= 4.0 * penalty
                        work[XRES + a, b] = w_over_big_w * dj2 + dq * dwdq * d_j1_dw
                for a in range(n_in):
                    for b in range(a, n_in):
                        step = mats[d, k, ALPHA, a, b] * transient * work[XRES + a, b]
                        if step > 0.1 * largest:
                            mats[d, k, ALPHA, a, b] *= 0.5
                        else:
                            mats[d, k, M_, a, b] -= step
                for a in range(n_in):
                    for b in range(a, n_in):
                        value = 0.0
                        for i in range(a + 1):
                            value += mats[d, k, M_, i, a] * mats[d, k, M_, i, b]
                        mats[d, k, D_, a, b] = value
                        mats[d, k, D_, b, a] = value
            for j in range(n_reg):
                if vecs[d, k, N_DATA, j] * (1.0 - lam0) > 0.1:
                    lam = vecs[d, k, LAMBDA, j]
                    s_j = vecs[d, k, S_, j]
                    vecs[d, k, H_, j] = (
                        lam * vecs[d, k, H_, j] + (w / (1.0 - h)) * s_j * e_cv_k * transient
                    )
                    vecs[d, k, R_, j] = (
                        lam * vecs[d, k, R_, j]
                        + (w * w * e_cv_k * e_cv_k / (1.0 - h)) * s_j * s_j * transient
                    )

        # Another projection when the last one still cut the cross-validated error enough.
        if n_reg < n_in:
            last = vecs[d, k, SUM_ECV2, n_reg - 1] / vecs[d, k, SUM_W, n_reg - 1] + 1e-10
            before = vecs[d, k, SUM_ECV2, n_reg - 2] / vecs[d, k, SUM_W, n_reg - 2] + 1e-10
            if (
                last < constants[ADD_THRESHOLD] * before
                and vecs[d, k, N_DATA, n_reg - 1] > 0.99 * vecs[d, k, N_DATA, 0]
                and vecs[d, k, N_DATA, n_reg - 1] * (1.0 - vecs[d, k, LAMBDA, n_reg - 1]) > 0.5
            ):
                j = n_reg
                for i in range(n_in):
                    mats[d, k, SXY, j, i] = 0.0
                    mats[d, k, SSX, j, i] = 0.0
                    mats[d, k, U_, j, i] = 0.0
                    mats[d, k, P_, j, i] = 0.0
                mats[d, k, U_, j, j] = 1.0
                mats[d, k, P_, j, j] = 1.0
                for row in (BETA, SSY, H_, R_, SUM_ECV2, N_DATA, S_):
                    vecs[d, k, row, j] = 0.0
                vecs[d, k, SSS2, j] = constants[INIT_S2]
                vecs[d, k, SUM_W, j] = 1e-10
                vecs[d, k, LAMBDA, j] = constants[INIT_LAMBDA]
                n_reg += 1
                scal[d, k, NREG] = n_reg

        # Forgetting.
        for j in range(n_reg):
            lam = vecs[d, k, LAMBDA, j]
            vecs[d, k, N_DATA, j] = vecs[d, k, N_DATA, j] * lam + 1.0
            vecs[d, k, LAMBDA, j] = constants[TAU_LAMBDA] * lam + constants[FINAL_LAMBDA] * (
                1.0 - constants[TAU_LAMBDA]
            )
    return w_max, i_max, w_sec, i_sec


@njit(cache=True)
def add_field(d, k, y, template, mats, vecs, scal, constants, work):
    """Row k of output d becomes a new field centred on the normalised input (``work[Z]``):
    from init_D's factor and init_alpha, or with the metric, learning rates, beta0 and
    projection count of field ``template`` (>= 0)."""
    n = work.shape[1]
    mats[d, k, :, :, :] = 0.0
    vecs[d, k, :, :] = 0.0
    scal[d, k, :] = 0.0
    if template >= 0:
        for plane in (M_, D_, ALPHA):
            for a in range(n):
                for b in range(n):
                    mats[d, k, plane, a, b] = mats[d, template, plane, a, b]
        scal[d, k, BETA0] = scal[d, template, BETA0]
        n_reg = int(scal[d, template, NREG])
    else:
        init_m = LOW + 2 * n
        for a in range(n):
            for b in range(n):
                mats[d, k, M_, a, b] = constants[init_m + a * n + b]
                value = 0.0
                for i in range(n):
                    value += constants[init_m + i * n + a] * constants[init_m + i * n + b]
                mats[d, k, D_, a, b] = value
                mats[d, k, ALPHA, a, b] = constants[INIT_ALPHA]
        scal[d, k, BETA0] = y
        n_reg = 2 if n > 1 else 1
    scal[d, k, NREG] = n_reg
    for i in range(n):
        vecs[d, k, C_, i] = work[Z, i]
    for j in range(n_reg):
        mats[d, k, U_, j, j] = 1.0
        mats[d, k, P_, j, j] = 1.0
        vecs[d, k, SSS2, j] = constants[INIT_S2]
        vecs[d, k, SUM_W, j] = 1e-10
        vecs[d, k, N_DATA, j] = 1e-10
        vecs[d, k, LAMBDA, j] = constants[INIT_LAMBDA]


@njit(cache=True)
def _remove_field(mats, vecs, scal, k, last):
    """Prune field k: the last field (row ``last``) moves into its row."""
    mats[k, :, :, :] = mats[last]
    vecs[k, :, :] = vecs[last]
    scal[k, :] = scal[last]
    mats[last, :, :, :] = 0.0
    vecs[last, :, :] = 0.0
    scal[last, :] = 0.0


@njit(cache=True)
def update(x, y, mats, vecs, scal, counts, pending, constants):
    """Learn the sample (x, y) (x in the input box's units): update every active field of
    every output, then add or prune that output's fields.

    Returns -1, having changed nothing, when x or y holds a NaN or an infinity. Otherwise
    the number of fields pruned plus ``PENDING`` times the number of outputs that need a
    new field but have no free row: for those ``pending[d]`` is the field whose metric
    the new one copies (-1: from init_D), for the others ``NO_FIELD``.
    """
    n_in = x.size
    work = np.empty((XRES + n_in, n_in))
    if not normalise(x, constants, work[Z]):
        return -1
    for d in range(y.size):
        if not math.isfinite(y[d]):
            return -1
    w_gen, w_prune = constants[W_GEN], constants[W_PRUNE]
    floor = min(UPDATE_CUTOFF, 0.1 * w_gen, w_prune)
    # exp(-q / 2) < floor / 1.6 beyond it: a margin far above exp's rounding.
    q_limit = min(-2.0 * math.log(floor) + 1.0, Q_UNDERFLOW)
    capacity = mats.shape[1]
    active, weights = np.empty(capacity, dtype=np.int64), np.empty(capacity)
    status = 0
    for d in range(y.size):
        pending[d] = NO_FIELD
        n_rfs = counts[d]
        w_max, i_max, w_sec, i_sec = _update_output(
            d, y[d], mats, vecs, scal, n_rfs, constants, q_limit, work, active, weights
        )
        if w_max <= w_gen:
            template = -1
            if w_max > 0.1 * w_gen and scal[d, i_max, TRUST] != 0.0:
                template = i_max
            if n_rfs == capacity:
                pending[d] = template
                status += PENDING
            else:
                add_field(d, n_rfs, y[d], template, mats, vecs, scal, constants, work)
                counts[d] = n_rfs + 1
        elif w_sec > w_prune:
            trace_max = 0.0
            trace_sec = 0.0
            for i in range(n_in):
                trace_max += mats[d, i_max, D_, i, i]
                trace_sec += mats[d, i_sec, D_, i, i]
            _remove_field(
                mats[d], vecs[d], scal[d], i_sec if trace_sec > trace_max else i_max, n_rfs - 1
            )
            counts[d] = n_rfs - 1
            status += 1
    return status


@njit(cache=True)
def predict(x, mats, vecs, scal, counts, constants, out):
    """``out[d]``: output d's activation-weighted mean of the trustworthy fields' local linear
    predictions at x (0 when no trustworthy field is active). False, with ``out``
    unfinished, when x holds a NaN or an infinity."""
    n_in = x.size
    z, dx = np.empty(n_in), np.empty(n_in)
    if not normalise(x, constants, z):
        return False
    diag_only = constants[DIAG_ONLY] != 0.0
    for d in range(out.size):
        total, weights = 0.0, 0.0
        for k in range(counts[d]):
            if scal[d, k, TRUST] == 0.0:
                continue
            for i in range(n_in):
                dx[i] = z[i] - vecs[d, k, C_, i]
            q = 0.0
            if diag_only:  # as in _update_output
                for i in range(n_in):
                    q += dx[i] * (mats[d, k, D_, i, i] * dx[i])
            else:
                for i in range(n_in):
                    row = 0.0
                    for j in range(n_in):
                        row += mats[d, k, D_, i, j] * dx[j]
                    q += dx[i] * row
            if q > Q_UNDERFLOW:
                continue  # w = 0
            w = np.exp(-0.5 * q)
            if not w > 0.0:
                continue
            n_reg = int(scal[d, k, NREG])
            if vecs[d, k, N_DATA, n_reg - 1] <= 2.0 * n_in:
                n_reg -= 1
            for i in range(n_in):
                dx[i] = z[i] - vecs[d, k, MEAN_X, i]
            local = scal[d, k, BETA0]
            for j in range(n_reg):
                value = 0.0
                for i in range(n_in):
                    value += mats[d, k, U_, j, i] * dx[i]
                local += vecs[d, k, BETA, j] * value
                for i in range(n_in):
                    dx[i] -= mats[d, k, P_, j, i] * value
            total += w * local
            weights += w
        out[d] = total / weights if weights > 0.0 else 0.0
    return True
