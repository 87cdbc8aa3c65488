"""One kernel call from Python (CPython binding or ctypes), and many states in one call (``pycoop bench``).

The figures of :func:`binding_and_batch`, for the planar seed (beside Pinocchio's per-arm terms)
and for the two UR5s (:func:`spatial_binding_and_batch`), and their lines of text
(:func:`binding_and_batch_lines`).
"""
import time

import numpy as np

from .._library import binding, use_binding
from ..defaults import resolve
from .._pack import pack
from ..model import Model, regressor, terms
from ._native import kernel_c_loop_ns
from .pinocchio_planar import pinocchio_terms_ns
from .scenarios import spatial_inputs, spatial_scenario
from .timing import median, median_ns

__all__ = ["binding_and_batch", "spatial_binding_and_batch", "binding_and_batch_lines", "BATCH_STATES"]

#: states of the batched figures
BATCH_STATES = 10_000


def _kernels_via(library, enabled):
    """{name: Kernel} of every kernel of ``library``, made with the CPython binding on or off."""
    previous = use_binding(enabled)
    try:
        return {name: library.kernel(name) for name in library.manifest["kernels"]}
    finally:
        use_binding(previous)


def binding_and_batch(model, values, out, repeats=7, k=BATCH_STATES, kernels=None):
    """The binding and batch figures of ``model`` at the inputs ``values`` (by input name),
    measured in the same run as ``out`` (whose Pinocchio figure they are compared with).

    Returns a dict with
      ``binding``: ``module`` (the extension's file, or None where it is not built), and
      ``per_call_ns`` {kernel: {"binding", "ctypes"}}: one ``Kernel`` call from Python through
      the CPython binding and through ctypes (the path where the binding is not built);
      ``terms_plus_W_api_ns`` {"binding", "ctypes"}: ``terms`` + ``regressor`` of
      ``pycoop.model`` at one state (every check included) with the kernels called either way;
      and, where Pinocchio ran, ``terms_plus_W_api_vs_pinocchio``: ours with the binding and
      Pinocchio's per-arm terms of both arms timed alternately, ``ours_ns``, ``pinocchio_ns`` and
      ``ratio`` (the median of the paired ratios, below 1: ours faster);
      ``batch``: ``states`` (k), and per kernel ``c_loop_ns`` (the C loop's ns per call, k calls
      timed beside each batched sample), ``batch_ns_per_state`` (``Kernel.batch``: one
      ``pycoop_kernel_eval_batch`` call, output arrays included, divided by k) and ``ratio`` (the
      median of the paired batch / C loop ratios, target <= 1.5); for terms and regressor also
      ``api_ns_per_state`` (the public batched call with every check, divided by k),
      ``api_single_ns`` (the same public call at one state), ``api_c_loop_ns`` (the C loops of
      the kernels the call evaluates: the planar regressor checks the closure's health first;
      a spatial model's Newton closure is not in it) and ``api_ratio`` (median paired ratio).

    ``kernels``: the kernels to batch (default: all of the model's).
    """
    library = model.library
    module = binding()
    names = list(kernels or library.manifest["kernels"])
    fast, slow = _kernels_via(library, True), _kernels_via(library, False)
    per_call = {}
    for name in library.manifest["kernels"]:
        inputs = [values[n] for n in fast[name].input_names]
        per_call[name] = {"binding": median_ns(lambda: fast[name](*inputs), repeats) if module else None,
                          "ctypes": median_ns(lambda: slow[name](*inputs), repeats)}
    q, dq, dqr, ddqr = values["q"], values["dq"], values["dqr"], values["ddqr"]
    api, calls = {}, {}
    for via, on in (("binding", True), ("ctypes", False)):
        data = model.create_data()
        data._kernels.update(_kernels_via(library, on))
        calls[via] = (lambda d: lambda: (terms(model, d, q, dq), regressor(model, d, q, dq, dqr, ddqr)))(data)
        api[via] = median_ns(calls[via], repeats) if on is False or module else None
    result = {"binding": {"module": getattr(module, "__file__", None), "per_call_ns": per_call,
                          "terms_plus_W_api_ns": api}}
    if out.get("pinocchio_both_arms_terms_ns") and api["binding"]:
        result["binding"]["terms_plus_W_api_vs_pinocchio"] = _paired_with_pinocchio(model, calls["binding"], repeats)

    batch = {"states": k, "kernels": {}}
    # each state's inputs as the kernels read them: column-major (a rotation matrix input)
    tiled = {name: np.ascontiguousarray(np.broadcast_to(np.ravel(v, order="F"), (k, np.size(v))))
             for name, v in values.items() if name not in ("kin", "theta")}
    for name in names:
        kernel = fast[name]
        inputs = [values[n] if n in ("kin", "theta") else tiled[n] for n in kernel.input_names]
        batch["kernels"][name] = _paired(lambda: kernel.batch(inputs, k), [slow[name]], values, k, repeats)
    Q, DQ, DQR, DDQR = (tiled[n] for n in ("q", "dq", "dqr", "ddqr"))
    data = model.create_data()
    evaluated = {"terms": ("terms",), "regressor": ("closure", "regressor") if model.closure.kernels_close else ("regressor",)}
    for name, call, single in (
            ("terms", lambda: terms(model, data, Q, DQ), lambda: terms(model, data, q, dq)),
            ("regressor", lambda: regressor(model, data, Q, DQ, DQR, DDQR),
             lambda: regressor(model, data, q, dq, dqr, ddqr))):
        api = _paired(call, [slow[e] for e in evaluated[name]], values, k, repeats)
        batch["kernels"].setdefault(name, {}).update({
            "api_ns_per_state": api["batch_ns_per_state"], "api_single_ns": median_ns(single, repeats, 20),
            "api_c_loop_ns": api["c_loop_ns"], "api_ratio": api["ratio"]})
    result["batch"] = batch
    return result


def _paired_with_pinocchio(model, ours, repeats):
    """{"ours_ns", "pinocchio_ns", "ratio"}: ``ours()`` and Pinocchio's both-arm terms
    (:func:`.pinocchio_planar.pinocchio_terms_ns`) timed alternately, one sample each per round;
    medians and the median of the paired ratios (below 1: ours faster)."""
    pairs = []
    for _ in range(repeats):
        mine = median_ns(ours, 1, 1000)
        theirs = pinocchio_terms_ns(model.scenario, repeats=1, number=1000, check_gravity=None)
        pairs.append((mine, theirs["both_arms_ns"]))
    return {"ours_ns": median([a for a, _ in pairs]), "pinocchio_ns": median([b for _, b in pairs]),
            "ratio": median([a / b for a, b in pairs])}


def spatial_binding_and_batch(repeats=7, k=BATCH_STATES):
    """``binding_and_batch`` for the two UR5s of :func:`.scenarios.spatial_scenario` (its model
    from the cache), batching terms, regressor, forward dynamics and the q̈-only kernel (no
    Pinocchio ratio: the Pinocchio figure of the run is the planar arms')."""
    scenario = spatial_scenario()
    model = Model(scenario)
    values = spatial_inputs(model, pack(resolve(scenario), model.library))
    return binding_and_batch(model, values, {}, repeats, k,
                             kernels=("terms", "regressor", "forward_dynamics", "plant_rhs"))


def _paired(batched, loops, values, k, repeats):
    """{"c_loop_ns", "batch_ns_per_state", "ratio"}: ``batched()`` (k states) timed per state,
    interleaved with the C loops of the kernels ``loops`` (k calls each, summed), so that both
    sides of each ratio see the same load; medians, and the median of the paired ratios."""
    pairs = []
    for kernel in loops:
        for buf, name in zip(kernel._in, kernel.input_names):
            buf[...] = values[name]
    batched()   # warm-up: the first large allocations of a size fault their pages in
    for _ in range(repeats):
        c_loop = sum(kernel_c_loop_ns(kernel, k) for kernel in loops)
        start = time.perf_counter()
        batched()
        pairs.append((c_loop, (time.perf_counter() - start) / k * 1e9))
    c_loop, per_state = (median([p[i] for p in pairs]) for i in (0, 1))
    return {"c_loop_ns": c_loop, "batch_ns_per_state": per_state, "ratio": median([b / c for c, b in pairs])}


def binding_and_batch_lines(r):
    """Lines of text for ``pycoop bench``'s table from the figures of ``binding_and_batch``."""
    b, lines = r["binding"], []
    lines.append(f"one kernel call from Python, binding ({'built' if b['module'] else 'not built'}) / ctypes, ns:")
    lines.append("  " + ", ".join(f"{name} {_ns(row['binding'])} / {row['ctypes']:.0f}"
                                  for name, row in b["per_call_ns"].items()))
    api = b["terms_plus_W_api_ns"]
    vs = b.get("terms_plus_W_api_vs_pinocchio")
    lines.append(f"H,N,G,B,T + W through Model: {_ns(api['binding'])} ns with the binding, {api['ctypes']:.0f} ns "
                 f"through ctypes" + ("" if vs is None else
                                      f"; timed alternately with Pinocchio's both-arm terms: {vs['ours_ns']:.0f} vs "
                                      f"{vs['pinocchio_ns']:.0f} ns, {vs['ratio']:.2f}x"))
    batch = r["batch"]
    lines.append(f"batched, {batch['states']} states in one call, ns per state (C loop per call; ratio):")
    for name, row in batch["kernels"].items():
        api_part = (f"; public API {row['api_ns_per_state']:.0f} (C loops {row['api_c_loop_ns']:.0f}; "
                    f"{row['api_ratio']:.2f}x; one state through the API {row['api_single_ns']:.0f})") \
            if "api_ns_per_state" in row else ""
        kernel_part = f"{row['batch_ns_per_state']:7.0f} (C loop {row['c_loop_ns']:.0f}; {row['ratio']:.2f}x)" \
            if "batch_ns_per_state" in row else "   (kernel not batched alone)"
        lines.append(f"  {name:18s} {kernel_part}{api_part}")
    return lines


def _ns(value):
    return "-" if value is None else f"{value:.0f}"
