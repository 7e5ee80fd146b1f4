"""LWPR's learn and predict rates against the authors' C library, in one run.

The compiled core (``LWPR``, core="compiled") and the authors' LWPR library (C, LGPL; not
part of this project: ``--c-library`` names a shared library built from its sources, and the
text file ``--c-build`` says how it was built, for the page) learn the same stream with the same
settings: 5 inputs uniform in [-1, 1]^5, 3 outputs (sin(2 x1 + x3), cos(2 x2) x4, x5), the
library's default settings but for ``init_D`` and ``w_gen``, which set how many receptive
fields the stream grows. The library is given the inputs as this project's learner
normalises them (its ``norm_in`` 1), so both see the same numbers, and the largest
difference of their predictions on 200 probes is printed beside the rates.

Each setting first learns ``--warm-up`` samples (untimed), then ``--samples`` more are
timed, ``--repeats`` times from copies of the warmed models (ours pickled, the library's
through its ``lwpr_duplicate_model``), ours and the library's in turn, and then as many
predictions. Rates are samples per second of the thread's CPU time, calls from Python
included: ``learn_one`` / ``predict_one`` for ours, ``lwpr_update`` / ``lwpr_predict``
through ctypes (argument objects made beforehand) for the library. What one ctypes call
costs is measured too (``lwpr_set_init_alpha`` with a value it refuses, so it returns at
once). Ratios are ours / library's, per repeat; the table gives the median and the range.

Without a library only our rates are printed, and the page, which holds the last
measurement against the library, is left as it is.

Usage: python benchmarks/bench_lwpr_speed.py [--c-library PATH --c-build FILE]
    [--warm-up N] [--samples N] [--repeats K] [--markdown [PATH]]
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import os
import pickle
import statistics
import time
from pathlib import Path

import numpy as np
from measurements import add_markdown_option, command, stamp_line, write_markdown

from learners.lwpr import LWPR

N_INPUTS, N_OUTPUTS = 5, 3
#: The library's defaults (lwpr_init_model), given to both learners explicitly.
LIBRARY_DEFAULTS = {
    "init_alpha": 50.0,
    "w_prune": 1.0,
    "penalty": 1e-6,
    "init_lambda": 0.999,
    "final_lambda": 0.99999,
    "tau_lambda": 0.9999,
    "add_threshold": 0.5,
    "init_S2": 1e-10,
    "update_D": True,
    "diag_only": True,
}
#: Name, the settings that differ from LIBRARY_DEFAULTS.
SETTINGS = (
    ("init_D 2, w_gen 0.1", {"init_D": 2.0, "w_gen": 0.1}),
    ("init_D 5, w_gen 0.1", {"init_D": 5.0, "w_gen": 0.1}),
    ("init_D 5, w_gen 0.1, full metric", {"init_D": 5.0, "w_gen": 0.1, "diag_only": False}),
    ("init_D 50, w_gen 0.2 (narrow fields)", {"init_D": 50.0, "w_gen": 0.2}),
)
PROBES = 200
#: The budget holds at the first settings' field counts (~130 and ~300).
BUDGET_SETTINGS = 2
LIBRARY_ENV = "LWPR_C_LIBRARY"


def stream(count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (count, N_INPUTS))
    y = np.stack([np.sin(2 * x[:, 0] + x[:, 2]), np.cos(2 * x[:, 1]) * x[:, 3], x[:, 4]], 1)
    return x, np.ascontiguousarray(y)


# --- the C library through ctypes ----------------------------------------------------------

_DOUBLES = ctypes.POINTER(ctypes.c_double)


_MODEL_DOUBLES = (
    "w_gen", "w_prune", "init_lambda", "final_lambda", "tau_lambda", "init_S2", "add_threshold",
)  # fmt: skip


class _Model(ctypes.Structure):
    """``LWPR_Model`` as the library's include/lwpr.h (1.2) lays it out."""

    _fields_ = (
        [(name, ctypes.c_int) for name in ("nIn", "nInStore", "nOut", "n_data")]
        + [("mean_x", _DOUBLES), ("var_x", _DOUBLES), ("name", ctypes.c_char_p)]
        + [("diag_only", ctypes.c_int), ("meta", ctypes.c_int)]
        + [("meta_rate", ctypes.c_double), ("penalty", ctypes.c_double)]
        + [(name, _DOUBLES) for name in ("init_alpha", "norm_in", "norm_out", "init_D", "init_M")]
        + [(name, ctypes.c_double) for name in _MODEL_DOUBLES]
        + [("kernel", ctypes.c_int), ("update_D", ctypes.c_int)]
        + [("sub", ctypes.c_void_p), ("ws", ctypes.c_void_p)]
        + [(name, _DOUBLES) for name in ("storage", "xn", "yn")]
    )


class _SubModel(ctypes.Structure):
    """``LWPR_SubModel``: one output's receptive fields."""

    _fields_ = [
        ("numRFS", ctypes.c_int),
        ("numPointers", ctypes.c_int),
        ("n_pruned", ctypes.c_int),
        ("rf", ctypes.c_void_p),
        ("model", ctypes.c_void_p),
    ]


class Library:
    """The functions of the library that the benchmark calls."""

    def __init__(self, path: str) -> None:
        self.path = Path(path)
        lib = ctypes.CDLL(str(path))
        model = ctypes.POINTER(_Model)
        signatures = {
            "lwpr_init_model": (ctypes.c_int, [model, ctypes.c_int, ctypes.c_int, ctypes.c_char_p]),
            "lwpr_free_model": (None, [model]),
            "lwpr_duplicate_model": (ctypes.c_int, [model, model]),
            "lwpr_set_init_D_spherical": (ctypes.c_int, [model, ctypes.c_double]),
            "lwpr_set_init_alpha": (ctypes.c_int, [model, ctypes.c_double]),
            "lwpr_update": (ctypes.c_int, [model, _DOUBLES, _DOUBLES, _DOUBLES, _DOUBLES]),
            "lwpr_predict": (None, [model, _DOUBLES, ctypes.c_double, *[_DOUBLES] * 3]),
        }
        for name, (result, arguments) in signatures.items():
            function = getattr(lib, name)
            function.restype, function.argtypes = result, arguments
            setattr(self, name[len("lwpr_") :], function)

    def model(self, settings: dict) -> _Model:
        model = _Model()
        if not self.init_model(ctypes.byref(model), N_INPUTS, N_OUTPUTS, None):
            raise MemoryError("lwpr_init_model failed")
        self.set_init_D_spherical(ctypes.byref(model), settings["init_D"])
        self.set_init_alpha(ctypes.byref(model), settings["init_alpha"])
        for name in ("w_gen", "w_prune", "penalty", "init_lambda", "final_lambda", "tau_lambda"):
            setattr(model, name, settings[name])
        model.add_threshold, model.init_S2 = settings["add_threshold"], settings["init_S2"]
        model.update_D, model.diag_only = int(settings["update_D"]), int(settings["diag_only"])
        return model

    def copy(self, model: _Model) -> _Model:
        duplicate = _Model()
        if not self.duplicate_model(ctypes.byref(duplicate), ctypes.byref(model)):
            raise MemoryError("lwpr_duplicate_model failed")
        return duplicate

    def fields(self, model: _Model) -> int:
        subs = ctypes.cast(model.sub, ctypes.POINTER(_SubModel))
        return sum(subs[d].numRFS for d in range(model.nOut))

    def call_cost(self, count: int = 200_000) -> float:
        """Seconds of one ctypes call that returns at once (alpha <= 0 is refused)."""
        model = self.model({**LIBRARY_DEFAULTS, "init_D": 1.0, "w_gen": 0.1})
        reference, refuse = ctypes.byref(model), self.set_init_alpha
        started = time.thread_time()
        for _ in range(count):
            refuse(reference, -1.0)
        cost = (time.thread_time() - started) / count
        self.free_model(reference)
        return cost


def pointers(rows: np.ndarray) -> list:
    return [row.ctypes.data_as(_DOUBLES) for row in rows]


# --- timing ---------------------------------------------------------------------------------


def ours_learn(model: LWPR, x: np.ndarray, y: np.ndarray) -> float:
    learn = model.learn_one
    started = time.thread_time()
    for xi, yi in zip(x, y, strict=True):
        learn(xi, yi)
    return len(x) / (time.thread_time() - started)


def ours_predict(model: LWPR, x: np.ndarray) -> float:
    predict = model.predict_one
    started = time.thread_time()
    for xi in x:
        predict(xi)
    return len(x) / (time.thread_time() - started)


def library_learn(library: Library, model: _Model, xs: list, ys: list) -> float:
    update, reference = library.update, ctypes.byref(model)
    started = time.thread_time()
    for xi, yi in zip(xs, ys, strict=True):
        update(reference, xi, yi, None, None)
    return len(xs) / (time.thread_time() - started)


def library_predict(library: Library, model: _Model, xs: list) -> float:
    predict, reference = library.predict, ctypes.byref(model)
    out = np.empty(N_OUTPUTS)
    pointer = out.ctypes.data_as(_DOUBLES)
    started = time.thread_time()
    for xi in xs:
        predict(reference, xi, 0.0, pointer, None, None)
    return len(xs) / (time.thread_time() - started)


def measure(name: str, settings: dict, library: Library | None, args) -> dict:
    """One setting: warm both learners, check they agree, time them in turn."""
    x, y = stream(args.warm_up + args.samples)
    ours = LWPR(low=-np.ones(N_INPUTS), high=np.ones(N_INPUTS), n_outputs=N_OUTPUTS, **settings)
    z = ours._normalise(x)  # what the library is given: the inputs as ours normalises them
    for xi, yi in zip(x[: args.warm_up], y[: args.warm_up], strict=True):
        ours.learn_one(xi, yi)
    timed_x, timed_y = x[args.warm_up :], y[args.warm_up :]
    row = {"name": name, "fields": sum(ours._n_rfs), "ours": {"learn": [], "predict": []}}
    probes = np.random.default_rng(1).uniform(-1, 1, (PROBES, N_INPUTS))
    if library is not None:
        theirs = library.model(settings)
        for zi, yi in zip(pointers(z[: args.warm_up]), pointers(y[: args.warm_up]), strict=True):
            library.update(ctypes.byref(theirs), zi, yi, None, None)
        if library.fields(theirs) != row["fields"]:
            raise RuntimeError(f"{name}: {library.fields(theirs)} fields in the library")
        out, difference = np.empty(N_OUTPUTS), 0.0
        for probe, zi in zip(probes, pointers(ours._normalise(probes)), strict=True):
            library.predict(ctypes.byref(theirs), zi, 0.0, out.ctypes.data_as(_DOUBLES), None, None)
            difference = max(difference, float(np.max(np.abs(out - ours.predict_one(probe)))))
        row["difference"] = difference
        row["theirs"] = {"learn": [], "predict": []}
        timed_z, timed_ys = pointers(z[args.warm_up :]), pointers(timed_y)
    for repeat in range(args.repeats):
        runs = ["ours", "theirs"] if library is not None else ["ours"]
        for who in runs if repeat % 2 == 0 else runs[::-1]:
            if who == "ours":
                copy = pickle.loads(pickle.dumps(ours))
                row["ours"]["learn"].append(ours_learn(copy, timed_x, timed_y))
                row["ours"]["predict"].append(ours_predict(ours, timed_x))
                row["end_fields"] = sum(copy._n_rfs)
            else:
                copy = library.copy(theirs)
                row["theirs"]["learn"].append(library_learn(library, copy, timed_z, timed_ys))
                row["theirs"]["predict"].append(library_predict(library, theirs, timed_z))
                row["end_fields_theirs"] = library.fields(copy)
                library.free_model(ctypes.byref(copy))
    if library is not None:
        library.free_model(ctypes.byref(theirs))
        if row["end_fields_theirs"] != row["end_fields"]:
            raise RuntimeError(f"{name}: the learners grew different numbers of fields")
    return row


def rate(values: list[float]) -> str:
    return f"{statistics.median(values):,.0f}"


def ratio(ours: list[float], theirs: list[float]) -> str:
    ratios = sorted(a / b for a, b in zip(ours, theirs, strict=True))
    return f"{statistics.median(ratios):.2f} ({ratios[0]:.2f}-{ratios[-1]:.2f})"


def table(rows: list[dict], with_library: bool) -> tuple[list[str], list[list[str]]]:
    header = ["setting", "fields (warm, end)", "learn_one /s, ours"]
    if with_library:
        header += ["lwpr_update /s, C", "learn ratio ours/C"]
    header += ["predict_one /s, ours"]
    if with_library:
        header += ["lwpr_predict /s, C", "predict ratio ours/C", "largest prediction difference"]
    cells = []
    for row in rows:
        line = [row["name"], f"{row['fields']}, {row['end_fields']}", rate(row["ours"]["learn"])]
        if with_library:
            line += [
                rate(row["theirs"]["learn"]),
                ratio(row["ours"]["learn"], row["theirs"]["learn"]),
            ]
        line += [rate(row["ours"]["predict"])]
        if with_library:
            line += [
                rate(row["theirs"]["predict"]),
                ratio(row["ours"]["predict"], row["theirs"]["predict"]),
                f"{row['difference']:.1e}",
            ]
        cells.append(line)
    return header, cells


def budget_line(rows: list[dict]) -> str:
    """The budget: learn_one at least as fast as the library's lwpr_update at ~130 and ~300
    fields (the first two settings), ratio of the medians and lowest repeat."""
    parts = []
    for row in rows[:BUDGET_SETTINGS]:
        ratios = [a / b for a, b in zip(row["ours"]["learn"], row["theirs"]["learn"], strict=True)]
        parts.append(
            f"{row['end_fields']} fields: {statistics.median(ratios):.2f}x "
            f"({'met' if statistics.median(ratios) >= 1.0 else 'NOT met'}; lowest repeat "
            f"{min(ratios):.2f}x)"
        )
    return "Budget: learn_one >= the library's lwpr_update in the same run; " + ", ".join(parts)


def library_note(library: Library, build: Path | None, call_cost: float) -> str:
    digest = hashlib.sha256(library.path.resolve().read_bytes()).hexdigest()[:16]
    how = build.read_text(encoding="utf-8").strip() if build else "(how it was built: not given)"
    return (
        f"**The C library.** {how} The file measured: "
        f"`{library.path.resolve().name}`, sha256 {digest}. One ctypes call that returns at "
        f"once cost {call_cost * 1e6:.2f} us in this run; each of the library's rates includes "
        f"one such call per sample, as each of ours includes a Python method call."
    )


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--c-library",
        default=os.environ.get(LIBRARY_ENV),
        help=f"the authors' LWPR built as a shared library (default: ${LIBRARY_ENV})",
    )
    parser.add_argument(
        "--c-build",
        type=Path,
        help="a text file saying how that library was built (copied to the page)",
    )
    parser.add_argument("--warm-up", type=int, default=3_000, help="untimed samples first")
    parser.add_argument("--samples", type=int, default=3_000, help="timed samples per repeat")
    parser.add_argument("--repeats", type=int, default=11, help="timed runs (median, range)")
    add_markdown_option(parser, "lwpr-speed")
    args = parser.parse_args(argv)
    library = Library(args.c_library) if args.c_library else None
    print(stamp_line())
    if library is None:
        print(f"no C library (--c-library or ${LIBRARY_ENV}): our rates only")
    rows = []
    for name, changed in SETTINGS:
        rows.append(measure(name, {**LIBRARY_DEFAULTS, **changed}, library, args))
        print(rows[-1]["name"], "done", flush=True)
    header, cells = table(rows, library is not None)
    print(" | ".join(header))
    for line in cells:
        print(" | ".join(line))
    call_cost = library.call_cost() if library is not None else 0.0
    if library is not None:
        print(f"one ctypes call: {call_cost * 1e6:.2f} us")
        print(budget_line(rows))
    if args.markdown:
        if library is None:
            print(f"{args.markdown} not written: it keeps the last measurement against the library")
            return rows
        noise = (
            f"Medians over {args.repeats} repeats, each timing ours and the library back to "
            "back (in turn first), with the range of the per-repeat ratios. CPU time of this "
            "thread on a machine shared with other work: the absolute rates move with its "
            "load, the ratios much less."
        )
        notes = (
            f"{args.warm_up:,} samples learned untimed, then {args.samples:,} timed per repeat "
            "from copies of the warmed models; `fields` counts all 3 outputs' receptive "
            "fields after the warm-up and after the timed samples (the library grew the same "
            "numbers). Settings: the library's defaults (init_alpha 50, penalty 1e-6, lambda "
            "0.999 -> 0.99999 with tau 0.9999, add_threshold 0.5, init_S2 1e-10, w_prune 1, "
            "diagonal metric, metric updates on) but for the ones named. The last column is "
            f"the largest difference of the two learners' predictions on {PROBES} uniform "
            "probes after the warm-up.\n\n"
            f"**{budget_line(rows)}.**\n\n" + library_note(library, args.c_build, call_cost)
        )
        write_markdown(
            args.markdown,
            "LWPR against the authors' C library",
            (header, cells),
            command(),
            noise,
            notes,
        )
    return rows


if __name__ == "__main__":
    main()
