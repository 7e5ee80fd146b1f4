"""LWPR: locally weighted projection regression (Vijayakumar, D'Souza and Schaal 2005).

S. Vijayakumar, A. D'Souza and S. Schaal, "Incremental online learning in high dimensions",
*Neural Computation* 17(12):2602-2634, 2005. Written here from the paper; the safety
heuristics the paper leaves open follow the authors' public library (LWPR 1.2, Klanke,
Vijayakumar and Schaal), as noted below.

The model is a set of receptive fields per output dimension (one independent LWPR model per
output, as in the library). Field k has a centre c_k, a distance metric D_k = M_k^T M_k (M_k
upper triangular, diagonal when ``diag_only``) and a local linear model fitted by incremental
partial least squares (PLS) on its weighted, mean-zero data. All arithmetic is in normalised
inputs ``z = 2 (x - low) / (high - low) - 1`` (the library's ``norm_in`` with the box's half
widths; a shift does not matter to a local method), so ``init_D`` is in units of the unit box.

Prediction at z::

    w_k   = exp(-(z - c_k)^T D_k (z - c_k) / 2)
    y_k   = beta0_k + sum_j beta_kj s_kj,   s = PLS projections of z - mean_k
    y     = sum_k w_k y_k / sum_k w_k      (trustworthy fields only; 0 when none is active)

Learning a sample (z, y) updates every field with w > 0.001, with its forgetting factors
lambda_j (one per projection)::

    means       W = lambda_1 sum_w_1;  mean <- (W mean + w z)/(W + w);  beta0 likewise with y
    PLS         for projection j on the residual input x_j and target t_j (t_1 = y - beta0,
                t_{j+1} = the residual after j projections, e_cv,j = y - beta0 - sum_{i<=j}
                beta_i s_i with the *old* coefficients: the leave-one-out error):
                  SXresYres_j <- (0.9 + 0.1 lambda_j) SXresYres_j + w t_j x_j,
                  u_j = SXresYres_j / |SXresYres_j|
                  SSs2_j <- lambda_j SSs2_j + w s_j^2,  SSYres_j <- lambda_j SSYres_j + w t_j s_j
                  SSXres_j <- lambda_j SSXres_j + w s_j x_j
                  beta_j = SSYres_j / SSs2_j,  p_j = SSXres_j / SSs2_j,  x_{j+1} = x_j - p_j s_j
    errors      sum_e_cv2_j <- lambda_j sum_e_cv2_j + w e_cv,j^2 (and sum_e2 for the fitted
                error), once the field has enough data (n_data (1 - lambda) > 0.1)
    metric      M <- M - alpha dJ/dM,  J = (1/W) sum w e_cv^2/(1 - h)^2 + (penalty/n) sum D_ij^2
                (the paper's stochastic leave-one-out gradient with its memory terms H and r;
                ``update_D``)
    projections add projection r+1 when sum_e_cv2_r/sum_w_r < add_threshold times that of
                projection r-1 (the last projection still cut the error) and it has seen the
                field's data (``add_threshold``)
    forgetting  n_data <- lambda n_data + 1;  lambda <- tau lambda + (1 - tau) final_lambda

Then, per output: a new field is centred on z when no field's activation exceeds ``w_gen``
(copying the metric of the most active field when that one is trustworthy and active above
w_gen / 10, else starting from ``init_D``); when two fields are both active above
``w_prune`` the one with the larger trace(D) (the narrower) is removed.

**Forgetting** is LWPR's own mechanism for non-stationarity: every sufficient statistic
of a field decays by lambda per update of that field, so a field's effective memory is about
1 / (1 - lambda) samples. lambda starts at ``init_lambda`` and approaches ``final_lambda``
with time constant 1 / (1 - ``tau_lambda``) updates of the field (defaults: a memory of
~1,000 samples at first, approaching ~100,000 with a time constant of 10,000 updates).
There is no change detector.

Library safety heuristics kept (documented in the library's manual): a field updates only
when w > 0.001; a field and a new projection are *trustworthy* (contribute to predictions)
after 2n samples; the metric step is scaled by min(1, (sum_e2 / sum_e_cv2)^4) and an element
whose step exceeds 0.1 max|M| halves its learning rate instead of moving; U's statistics
forget more slowly (0.9 + 0.1 lambda). Departures: no second-order meta learning of alpha
(the library's default is off too), only the Gaussian kernel, no confidence bounds.
"""

from __future__ import annotations

import warnings

import numpy as np

from learners import lwpr_core as core_
from learners.base import check_box, check_vector
from learners.lwpr_core import (
    ADD_THRESHOLD,
    ALPHA,
    BETA,
    BETA0,
    C_,
    D_,
    DIAG_ONLY,
    FINAL_LAMBDA,
    H_,
    INIT_LAMBDA,
    INIT_S2,
    LAMBDA,
    M_,
    MEAN_X,
    N_DATA,
    N_MATS,
    N_PARAMS,
    N_SCAL,
    N_VECS,
    NREG,
    P_,
    PENALTY,
    R_,
    S_,
    SSS2,
    SSX,
    SSY,
    SUM_E2,
    SUM_ECV2,
    SUM_W,
    SXY,
    TAU_LAMBDA,
    TRUST,
    U_,
    UPDATE_CUTOFF,
    UPDATE_D,
)
from learners.registry import (
    HyperparameterError,
    check_choice,
    check_flag,
    check_integer,
    check_number,
    register,
)

#: Fields allocated per output at first, doubled when full.
INITIAL_CAPACITY = 8

#: The library's example metric for inputs on [-1, 1]^2 (its cross.c): init_D, init_alpha and
#: penalty; the defaults up to ``EXAMPLE_INPUTS`` inputs.
EXAMPLE_INIT_D, EXAMPLE_INIT_ALPHA, EXAMPLE_PENALTY = 50.0, 50.0, 1e-6
#: Inputs up to which the example's metric is the default: the reach task has 5, and its
#: samples, which spread over about a third of its box per input, need fields that narrow
#: (init_D 25 there makes the median e3 2.5-2.8 times larger; docs/learners/lwpr.md).
EXAMPLE_INPUTS = 5
#: Beyond ``EXAMPLE_INPUTS`` inputs the default init_D falls as n^-WIDENING. Of the powers
#: 4, 4.5 and 5, 4.5 gave the lowest prequential MAE on the 10-input tuning streams of
#: benchmarks/measure_peer_defaults.py (0.500 and 0.526 of the running mean's, with 772 and
#: 2,899 fields in 20,000 samples; 4: 0.525, 0.563; 5: 0.562, 0.562); on the 20-input ones
#: all three are within 0.006. With the example's width every sample of those streams got a
#: field of its own (20,000) and none ever predicted.
WIDENING = 4.5
#: The fields are checked after max(FIRST_CHECK, 50 n) samples and every doubling of that
#: count, until an output with no trustworthy field (none predicts) or one that added a
#: field for more than GROWTH_SHARE of the samples is reported. On inputs that fill the box, the
#: default metric at 5 inputs has its first trustworthy field after 846 samples and a field
#: for 93 % of the first 1,024 (reported), at 10 inputs for 51 % of them (not reported); the
#: reach task has 139 fields per output after 1,024.
FIRST_CHECK = 1024
GROWTH_SHARE = 0.75


def _positive(value, name: str) -> float:
    return check_number(name, value, 0.0, low_open=True)


def _fraction(value, name: str) -> float:
    return check_number(name, value, 0.0, 1.0, low_open=True, high_open=True)


def default_metric(n_inputs: int) -> tuple[float, float, float]:
    """The defaults (init_D, init_alpha, penalty) of a model with ``n_inputs`` inputs.

    Up to ``EXAMPLE_INPUTS`` inputs, the library example's 50, 50 and 1e-6. Beyond, init_D is
    50 (5 / n)^4.5 (``WIDENING``), and init_alpha and the penalty follow it: init_alpha in
    proportion, the penalty as 1 / init_D^2. That keeps what the metric's gradient step does
    as in the example: the leave-one-out cost's gradient with respect to M scales as
    1 / sqrt(D) and M itself as sqrt(D), so the step relative to M goes as alpha / D; the
    penalty's gradient goes as penalty D^(3/2), so against the cost's as penalty D^2.
    """
    scale = min(1.0, (EXAMPLE_INPUTS / n_inputs) ** WIDENING)
    return EXAMPLE_INIT_D * scale, EXAMPLE_INIT_ALPHA * scale, EXAMPLE_PENALTY / scale**2


def _is_auto(value, name: str) -> bool:
    """Whether ``value`` asks for the derived default ("auto"; any other text is refused)."""
    if isinstance(value, str):
        check_choice(name, value, ("auto",))
        return True
    return False


def _diagonal(init_D, n: int) -> np.ndarray:
    """``init_D`` as n diagonal entries: one number for every input, or one per input."""
    values = init_D if isinstance(init_D, (list, tuple, np.ndarray)) else [init_D]
    if len(values) not in (1, n):
        raise HyperparameterError("init_D", f"init_D must be one number or {n}, got {init_D!r}")
    diagonal = [check_number("init_D", value, 0.0, low_open=True) for value in values]
    return np.full(n, diagonal[0]) if len(diagonal) == 1 else np.array(diagonal)


def _is_vector(value, size: int) -> bool:
    """Whether ``value`` can go to the compiled core as it is: a contiguous float64 vector
    of length ``size`` (NaN and infinities are the core's to find)."""
    return (
        type(value) is np.ndarray
        and value.dtype is _FLOAT64
        and value.shape == (size,)
        and value.strides == (8,)
    )


_FLOAT64 = np.dtype(np.float64)


class LWPR:
    """Locally weighted projection regression (see the module docstring for the rules).

    Args:
        low, high: the input box (any units); inputs are normalised to [-1, 1] by it.
        n_outputs: length of the output vector (one independent LWPR model per output).
        seed: accepted for the learner contract; LWPR has no randomness.
        init_D: initial distance metric of a new field, in normalised units: a number
            (spherical, D = init_D I) or one value per input (diagonal). Larger = narrower
            fields. "auto" (the default): ``default_metric`` of the input count, 50 up to 5
            inputs, as in the library's examples on [-1, 1]^2 (its generic default is 25,
            which reaches 1 mm on the reach task in 88 % of the last 100 trials instead of
            99 %), then 50 (5 / n)^4.5: 2.2 at 10 inputs, 0.098 at 20.
        init_alpha: initial learning rate of the distance metric (every element of M);
            "auto": 50 times the default init_D / 50 (50 up to 5 inputs).
        w_gen: a new field is added where no field's activation exceeds this (0.2 as in the
            library's examples; its generic default is 0.1).
        w_prune: of two fields both active above this, the narrower is pruned (1.0, the
            library's default, never prunes with a Gaussian kernel, whose activation is <= 1).
        penalty: weight of the smoothness penalty sum D_ij^2 (divided by the input count) in
            the distance metric's cost; larger = wider fields. "auto": 1e-6 times
            (50 / the default init_D)^2 (1e-6 up to 5 inputs).
        init_lambda, final_lambda, tau_lambda: the forgetting factor starts at init_lambda
            and moves towards final_lambda by lambda <- tau lambda + (1 - tau) final_lambda
            on each update of a field.
        add_threshold: a PLS projection is added while the last one still divides the
            cross-validated error by more than 1 / add_threshold.
        init_S2: initial value of a projection's variance statistic SSs2 (a regulariser).
        update_D: adapt the distance metrics by gradient descent on the leave-one-out cost.
        diag_only: keep the distance metrics diagonal (otherwise full, through M upper
            triangular).
        core: "compiled" (the numba kernels of ``learners.lwpr_core``) or "numpy" (the
            reference below); same results up to rounding.
    """

    def __init__(
        self,
        *,
        low,
        high,
        n_outputs: int,
        seed: int = 0,
        init_D: float | tuple[float, ...] | str = "auto",
        init_alpha: float | str = "auto",
        w_gen: float = 0.2,
        w_prune: float = 1.0,
        penalty: float | str = "auto",
        init_lambda: float = 0.999,
        final_lambda: float = 0.99999,
        tau_lambda: float = 0.9999,
        add_threshold: float = 0.5,
        init_S2: float = 1e-10,
        update_D: bool = True,
        diag_only: bool = True,
        core: str = "compiled",
    ) -> None:
        self.core = check_choice("core", core, ("compiled", "numpy"))
        self.low, self.high = check_box(low, high)
        self.n_outputs = check_integer("n_outputs", n_outputs, 1)
        self.seed = check_integer("seed", seed, 0)
        n = self.low.size
        auto_D, auto_alpha, auto_penalty = default_metric(n)
        self.init_D = auto_D if _is_auto(init_D, "init_D") else init_D
        diagonal = _diagonal(self.init_D, n)
        if _is_auto(init_alpha, "init_alpha"):
            init_alpha = auto_alpha
        self.init_alpha = _positive(init_alpha, "init_alpha")
        self.w_gen = _fraction(w_gen, "w_gen")
        self.w_prune = check_number("w_prune", w_prune, 0.0, 1.0, low_open=True)
        if _is_auto(penalty, "penalty"):
            penalty = auto_penalty
        self.penalty = check_number("penalty", penalty, 0.0)
        self.init_lambda = _fraction(init_lambda, "init_lambda")
        self.final_lambda = _fraction(final_lambda, "final_lambda")
        self.tau_lambda = check_number("tau_lambda", tau_lambda, 0.0, 1.0, high_open=True)
        self.add_threshold = _positive(add_threshold, "add_threshold")
        self.init_S2 = _positive(init_S2, "init_S2")
        self.update_D = check_flag("update_D", update_D)
        self.diag_only = check_flag("diag_only", diag_only)
        self._init_m = np.diag(np.sqrt(diagonal))  # upper-triangular factor of init_D
        self._params = np.zeros(N_PARAMS)
        self._params[[PENALTY, UPDATE_D, DIAG_ONLY, ADD_THRESHOLD]] = (
            self.penalty / n,
            float(self.update_D),
            float(self.diag_only),
            self.add_threshold,
        )
        self._params[[INIT_S2, INIT_LAMBDA, TAU_LAMBDA, FINAL_LAMBDA]] = (
            self.init_S2,
            self.init_lambda,
            self.tau_lambda,
            self.final_lambda,
        )
        self.n_learned = 0
        self.n_pruned = 0
        self._next_check = max(FIRST_CHECK, 50 * n)  # samples: see _check_fields
        # All outputs' fields, a row per output and field (layout in ``learners.lwpr_core``).
        self._mat_state = np.zeros((self.n_outputs, INITIAL_CAPACITY, N_MATS, n, n))
        self._vec_state = np.zeros((self.n_outputs, INITIAL_CAPACITY, N_VECS, n))
        self._scal_state = np.zeros((self.n_outputs, INITIAL_CAPACITY, N_SCAL))
        self._counts = np.zeros(self.n_outputs, dtype=np.int64)
        self._pending = np.zeros(self.n_outputs, dtype=np.int64)

    @property
    def n_inputs(self) -> int:
        return self.low.size

    @property
    def _mats(self) -> list[np.ndarray]:
        """Per output, its fields' matrices (views of the state: writes go through)."""
        return list(self._mat_state)

    @property
    def _vecs(self) -> list[np.ndarray]:
        return list(self._vec_state)

    @property
    def _scal(self) -> list[np.ndarray]:
        return list(self._scal_state)

    @property
    def _n_rfs(self) -> list[int]:
        """Per output, its number of receptive fields."""
        return self._counts.tolist()

    def _core_constants(self) -> np.ndarray:
        """The settings as the compiled core takes them, packed on first use."""
        try:
            return self._constants
        except AttributeError:
            self._constants = core_.pack_constants(
                self._params, self.w_gen, self.w_prune, self.init_alpha, self.low, self.high,
                self._init_m,
            )  # fmt: skip
            return self._constants

    def _normalise(self, x: np.ndarray) -> np.ndarray:
        return 2.0 * (x - self.low) / (self.high - self.low) - 1.0

    def predict_one(self, x) -> np.ndarray:
        """The activation-weighted blend of the local models at ``x``; shape (n_outputs,)."""
        if self.core == "compiled":
            if not _is_vector(x, self.low.size):
                x = check_vector(x, self.n_inputs, "x")
            out = np.empty(self.n_outputs)
            state = (self._mat_state, self._vec_state, self._scal_state, self._counts)
            if not core_.predict(x, *state, self._core_constants(), out):
                check_vector(x, self.n_inputs, "x")  # raises, naming the bad value
            return out
        z = self._normalise(check_vector(x, self.n_inputs, "x"))
        return np.array(
            [
                reference_predict(
                    z, self._mat_state[d], self._vec_state[d], self._scal_state[d], self._counts[d]
                )
                for d in range(self.n_outputs)
            ]
        )

    def learn_one(self, x, y) -> None:
        """Update every active field, then add or prune fields (rules in the module doc)."""
        if self.core == "compiled":
            if not (_is_vector(x, self.low.size) and _is_vector(y, self.n_outputs)):
                x = check_vector(x, self.n_inputs, "x")
                y = check_vector(y, self.n_outputs, "y")
            status = core_.update(
                x, y, self._mat_state, self._vec_state, self._scal_state, self._counts,
                self._pending, self._core_constants(),
            )  # fmt: skip
            if status:
                self._after_update(status, x, y)
            self.n_learned += 1
            if self.n_learned == self._next_check:
                self._check_fields()
            return
        z = self._normalise(check_vector(x, self.n_inputs, "x"))
        target = check_vector(y, self.n_outputs, "y")
        for d in range(self.n_outputs):
            mats, vecs, scal = self._mat_state[d], self._vec_state[d], self._scal_state[d]
            w_max, i_max, w_sec, i_sec = reference_update(
                z, target[d], mats, vecs, scal, self._counts[d], self._params
            )
            if w_max <= self.w_gen:
                template = i_max if w_max > 0.1 * self.w_gen and scal[i_max, TRUST] else -1
                self._add_field(d, z, target[d], template)
            elif w_sec > self.w_prune:
                trace_max = np.trace(mats[i_max, D_])
                trace_sec = np.trace(mats[i_sec, D_])
                self._remove_field(d, i_sec if trace_sec > trace_max else i_max)
        self.n_learned += 1
        if self.n_learned == self._next_check:
            self._check_fields()

    def _check_fields(self) -> None:
        """Say once (``warnings.warn``) when no field of an output predicts or an output
        added a field for most samples (``FIRST_CHECK``, ``GROWTH_SHARE``); both have one
        cause and one cure, so the first said ends the checks."""
        self._next_check *= 2
        n, learned = self.n_inputs, self.n_learned
        widths = np.atleast_1d(self.init_D)
        shown = ", ".join(f"{value:.3g}" for value in widths)
        metric = f"init_D {shown if widths.size == 1 else '(' + shown + ')'}, w_gen {self.w_gen:g}"
        auto = default_metric(n)[0]
        wider = auto if auto < np.mean(widths) else np.mean(widths) / 4
        default = "" if wider == auto else f"; the default for {n} inputs is {auto:.3g}"
        advice = f"a smaller init_D (e.g. {wider:.3g}{default})"
        for d in range(self.n_outputs):
            count = int(self._counts[d])
            if not np.any(self._scal_state[d, :count, TRUST]):
                message = (
                    f"after {learned} samples no receptive field of output {d} has learned "
                    f"the more than {2 * n} samples a field needs to predict ({count} fields, "
                    f"{metric}), so every prediction is 0: the fields are too narrow for "
                    f"these inputs; {advice} or a box (low, high) that fits the inputs "
                    "widens them"
                )
            elif count > GROWTH_SHARE * learned:
                message = (
                    f"output {d} has {count} receptive fields after {learned} samples, a new "
                    f"one for {count / learned:.0%} of them ({metric}): fields this narrow "
                    f"for how the inputs fill the box each see few samples (a field predicts "
                    f"after more than {2 * n}) and cost memory; {advice} or a smaller w_gen "
                    "makes fewer"
                )
            else:
                continue
            warnings.warn(f"LWPR: {message} (said once)", UserWarning, stacklevel=3)
            self._next_check = 0  # n_learned is never 0 again: no more checks
            return

    def _after_update(self, status: int, x: np.ndarray, y: np.ndarray) -> None:
        """The rare outcomes of the compiled update: a bad sample (nothing was learned),
        pruned fields, and new fields that need room first."""
        if status < 0:
            check_vector(x, self.n_inputs, "x")  # one of them raises, naming the bad value
            check_vector(y, self.n_outputs, "y")
            return
        self.n_pruned += status % core_.PENDING
        if status >= core_.PENDING:
            z = self._normalise(x)
            for d in np.flatnonzero(self._pending != core_.NO_FIELD):
                self._add_field(d, z, y[d], int(self._pending[d]))

    def _add_field(self, d: int, z: np.ndarray, y: float, template: int) -> None:
        """A new field centred on z, from ``init_D`` or from the metric of field ``template``."""
        if self._counts[d] == self._mat_state.shape[1]:
            self._mat_state, self._vec_state, self._scal_state = (
                np.concatenate([a, np.zeros_like(a)], axis=1)
                for a in (self._mat_state, self._vec_state, self._scal_state)
            )
        mats, vecs, scal = self._mat_state[d], self._vec_state[d], self._scal_state[d]
        k = self._counts[d]
        n = self.n_inputs
        mats[k], vecs[k], scal[k] = 0.0, 0.0, 0.0
        if template >= 0:
            for plane in (M_, D_, ALPHA):
                mats[k, plane] = mats[template, plane]
            scal[k, BETA0] = scal[template, BETA0]
            n_reg = int(scal[template, NREG])
        else:
            mats[k, M_] = self._init_m
            mats[k, D_] = self._init_m.T @ self._init_m
            mats[k, ALPHA] = self.init_alpha
            scal[k, BETA0] = y
            n_reg = 2 if n > 1 else 1
        scal[k, NREG] = n_reg
        vecs[k, C_] = z
        for j in range(n_reg):
            mats[k, U_, j, j] = 1.0
            mats[k, P_, j, j] = 1.0
        vecs[k, SSS2, :n_reg] = self.init_S2
        vecs[k, SUM_W, :n_reg] = 1e-10
        vecs[k, N_DATA, :n_reg] = 1e-10
        vecs[k, LAMBDA, :n_reg] = self.init_lambda
        self._counts[d] = k + 1

    def _remove_field(self, d: int, k: int) -> None:
        """Prune field k: the last field moves into its row."""
        last = self._counts[d] - 1
        for array in (self._mat_state[d], self._vec_state[d], self._scal_state[d]):
            array[k] = array[last]
            array[last] = 0.0
        self._counts[d] = last
        self.n_pruned += 1

    def stats(self) -> dict[str, float]:
        """Receptive fields (all outputs), stored samples (none), memory and forgetting."""
        fields = float(sum(self._n_rfs))
        arrays = self._mats + self._vecs + self._scal
        lambdas = [
            self._vec_state[d, k, LAMBDA, 0]
            for d in range(self.n_outputs)
            for k in range(self._counts[d])
        ]
        return {
            "n_nodes": fields,
            "n_receptive_fields": fields,
            "n_samples": 0.0,
            "memory_bytes": float(sum(a.nbytes for a in arrays)),
            "n_learned": float(self.n_learned),
            "n_pruned": float(self.n_pruned),
            "mean_lambda": float(np.mean(lambdas)) if lambdas else self.init_lambda,
        }


# --- numpy reference: the definition the compiled core is tested against ----------------


def _projections(x: np.ndarray, u: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PLS projections s_j = u_j . x_j with x_{j+1} = x_j - p_j s_j; returns (s, x_j rows)."""
    s = np.zeros(u.shape[0])
    residuals = np.zeros_like(u)
    for j in range(u.shape[0]):
        residuals[j] = x
        s[j] = u[j] @ x
        x = x - p[j] * s[j]
    return s, residuals


def _reference_regression(k, xmz, ymz, w, mats, vecs, scal):
    n = xmz.size
    r = int(scal[k, NREG])
    u, p, sxy, ssx = (mats[k, plane, :r] for plane in (U_, P_, SXY, SSX))
    lam = vecs[k, LAMBDA, :r].copy()
    s, residuals = _projections(xmz, u, p)
    vecs[k, SUM_W, :r] = vecs[k, SUM_W, :r] * lam + w
    e_cv = ymz - np.cumsum(vecs[k, BETA, :r] * s)
    targets = np.concatenate(([ymz], e_cv[:-1]))
    sxy[:] = sxy * (0.9 + 0.1 * lam)[:, None] + w * targets[:, None] * residuals
    norms = np.sqrt(np.sum(sxy**2, axis=1))
    keep = norms**2 > 1e-24
    u[keep] = sxy[keep] / norms[keep, None]
    vecs[k, SSS2, :r] = lam * vecs[k, SSS2, :r] + w * s**2
    vecs[k, SSY, :r] = lam * vecs[k, SSY, :r] + w * targets * s
    ssx[:] = lam[:, None] * ssx + w * s[:, None] * residuals
    vecs[k, BETA, :r] = vecs[k, SSY, :r] / vecs[k, SSS2, :r]
    p[:] = ssx / vecs[k, SSS2, :r, None]
    s_new, _ = _projections(xmz, u, p)
    vecs[k, S_, :r] = s_new
    used = r if vecs[k, N_DATA, r - 1] > 2 * n else r - 1
    e = ymz - vecs[k, BETA, :used] @ s_new[:used]
    if vecs[k, N_DATA, 0] * (1 - vecs[k, LAMBDA, 0]) > 0.1:
        scal[k, SUM_E2] = scal[k, SUM_E2] * lam[r - 1] + w * e**2
        vecs[k, SUM_ECV2, :r] = vecs[k, SUM_ECV2, :r] * lam + w * e_cv**2
    if vecs[k, N_DATA, 0] > 2 * n:
        scal[k, TRUST] = 1.0
    return (e_cv[used - 1] if used > 0 else ymz), e


def _reference_metric(k, dx, w, e_cv, e, mats, vecs, scal, params):
    n = dx.size
    r = int(scal[k, NREG])
    lam0 = vecs[k, LAMBDA, 0]
    ok = vecs[k, N_DATA, :r] * (1 - lam0) > 0.1
    if not ok[0]:
        return
    s, sss2 = vecs[k, S_, :r], vecs[k, SSS2, :r]
    h = w * np.sum(np.where(ok, s**2 / sss2, 0.0))
    big_w = vecs[k, SUM_W, 0]
    last = r - 1 if r == 1 or vecs[k, N_DATA, r - 1] > 2 * n else r - 2
    big_e = vecs[k, SUM_ECV2, last]
    transient = min(1.0, (scal[k, SUM_E2] / (big_e + 1e-10)) ** 4)
    ps = np.where(ok, s / sss2, 0.0)
    d_j1_dw = (
        -big_e / big_w
        + e_cv**2
        - np.sum(2 * ps * e * vecs[k, H_, :r] + 2 * ps**2 * vecs[k, R_, :r])
    ) / big_w
    m, d = mats[k, M_], mats[k, D_]
    mask = np.eye(n, dtype=bool) if params[DIAG_ONLY] else np.triu(np.ones((n, n), dtype=bool))
    # q = |M dx|^2, so dq/dM = 2 (M dx) dx^T; d(sum D_ij^2)/dM = 4 M D; dw/dq = -w/2.
    dw_dm = -0.5 * w * 2.0 * np.outer(m @ dx, dx)
    grad = (w / big_w) * 4.0 * params[PENALTY] * (m @ d) + dw_dm * d_j1_dw
    step = mats[k, ALPHA] * transient * grad
    too_big = mask & (step > 0.1 * np.max(np.abs(m[mask])))
    mats[k, ALPHA][too_big] *= 0.5
    move = mask & ~too_big
    m[move] -= step[move]
    d[:] = m.T @ m
    lam = vecs[k, LAMBDA, :r]
    gain = transient / (1 - h)
    h_new = lam * vecs[k, H_, :r] + gain * w * s * e_cv
    r_new = lam * vecs[k, R_, :r] + gain * w**2 * e_cv**2 * s**2
    vecs[k, H_, :r] = np.where(ok, h_new, vecs[k, H_, :r])
    vecs[k, R_, :r] = np.where(ok, r_new, vecs[k, R_, :r])


def _reference_add_projection(k, mats, vecs, scal, params):
    n = mats.shape[2]
    r = int(scal[k, NREG])
    if r >= n:
        return
    mse = vecs[k, SUM_ECV2, :r] / vecs[k, SUM_W, :r] + 1e-10
    n_data, lam = vecs[k, N_DATA], vecs[k, LAMBDA]
    if (
        mse[r - 1] < params[ADD_THRESHOLD] * mse[r - 2]
        and n_data[r - 1] > 0.99 * n_data[0]
        and n_data[r - 1] * (1 - lam[r - 1]) > 0.5
    ):
        for plane in (SXY, SSX, U_, P_):
            mats[k, plane, r] = 0.0
        mats[k, U_, r, r] = mats[k, P_, r, r] = 1.0
        vecs[k, [BETA, SSY, H_, R_, SUM_ECV2, N_DATA, S_], r] = 0.0
        vecs[k, SSS2, r] = params[INIT_S2]
        vecs[k, SUM_W, r] = 1e-10
        vecs[k, LAMBDA, r] = params[INIT_LAMBDA]
        scal[k, NREG] = r + 1


def _activations(z, mats, vecs, n_rfs) -> np.ndarray:
    offsets = z - vecs[:n_rfs, C_]
    return np.exp(-0.5 * np.einsum("ki,kij,kj->k", offsets, mats[:n_rfs, D_], offsets))


def reference_update(z, y, mats, vecs, scal, n_rfs, params):
    """numpy reference of one output's update in ``lwpr_core.update`` (``_update_output``):
    updates the fields, returns (w_max, i_max, w_sec, i_sec); adding and pruning is left to
    the caller."""
    w_all = _activations(z, mats, vecs, n_rfs)
    for k in np.flatnonzero(w_all > UPDATE_CUTOFF):
        w = w_all[k]
        old = vecs[k, SUM_W, 0] * vecs[k, LAMBDA, 0]
        vecs[k, MEAN_X] = (old * vecs[k, MEAN_X] + w * z) / (old + w)
        scal[k, BETA0] = (old * scal[k, BETA0] + w * y) / (old + w)
        e_cv, e = _reference_regression(
            k, z - vecs[k, MEAN_X], y - scal[k, BETA0], w, mats, vecs, scal
        )
        if params[UPDATE_D]:
            _reference_metric(k, z - vecs[k, C_], w, e_cv, e, mats, vecs, scal, params)
        _reference_add_projection(k, mats, vecs, scal, params)
        r = int(scal[k, NREG])
        vecs[k, N_DATA, :r] = vecs[k, N_DATA, :r] * vecs[k, LAMBDA, :r] + 1.0
        vecs[k, LAMBDA, :r] = params[TAU_LAMBDA] * vecs[k, LAMBDA, :r] + params[FINAL_LAMBDA] * (
            1.0 - params[TAU_LAMBDA]
        )
    order = np.argsort(-w_all, kind="stable")
    top = [(float(w_all[i]), int(i)) for i in order[:2] if w_all[i] > 0.0]
    top += [(0.0, -1)] * (2 - len(top))
    return top[0][0], top[0][1], top[1][0], top[1][1]


def reference_predict(z, mats, vecs, scal, n_rfs) -> float:
    """numpy reference of one output's prediction in ``lwpr_core.predict``."""
    n = z.size
    w_all = _activations(z, mats, vecs, n_rfs)
    total = weights = 0.0
    for k in range(n_rfs):
        if not (scal[k, TRUST] and w_all[k] > 0.0):
            continue
        r = int(scal[k, NREG])
        if vecs[k, N_DATA, r - 1] <= 2 * n:
            r -= 1
        s, _ = _projections(z - vecs[k, MEAN_X], mats[k, U_, :r], mats[k, P_, :r])
        total += w_all[k] * (scal[k, BETA0] + vecs[k, BETA, :r] @ s)
        weights += w_all[k]
    return total / weights if weights > 0.0 else 0.0


register("lwpr", LWPR, "Locally weighted projection regression (Vijayakumar, D'Souza, Schaal)")
