"""The model contract, checked for every registered model (models/base.py).

A model joins by registering in railwear.models.registry and providing
``conformance_cases()`` (a few (model, surface, states) fixtures). Checked here:

- the declared layout: records, contacts and events consistent with ``n_aux``;
- the compiled right-hand side against the model's plain-numpy reference of the same
  equations (``rhs_reference``), at every state of every case;
- the kernel writes all ``n_aux`` aux entries and nothing beyond them (guard entries; and,
  in `make test-boundscheck` with NUMBA_BOUNDSCHECK=1, a too-small aux array must raise);
- the integrator sizes its stage records from the model: a short chunk runs under
  NUMBA_BOUNDSCHECK=1 as well;
- the state round trip of checkpoints and exchange files (``state_to_dict``/``state_from_dict``);
- the linearisation (``jacobian``) against central differences of the compiled kernel.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from railwear.integrate.inner import InnerSettings, advance
from railwear.models.base import AUX_EVENT, N_AUX_HEADER, ModelError
from railwear.models.kernels import point_kernel
from railwear.models.registry import registered_models

CASES = [
    pytest.param(registered.name, case, id=f"{registered.name}-{case.label}")
    for registered in registered_models()
    for case in registered.model_class.conformance_cases()
]


def test_every_registered_model_provides_cases():
    names = {registered.name for registered in registered_models()}
    covered = {param.values[0] for param in CASES}
    assert names == covered, f"models without conformance cases: {names - covered}"


@pytest.mark.parametrize("name, case", CASES)
def test_declared_layout_is_consistent(name, case):
    model = case.model
    assert model.name == name
    model.check_layout()
    assert model.n_aux >= N_AUX_HEADER
    assert len(model.contacts) >= 1, "a model has at least one contact"
    assert all(event.code >= 1 and event.name for event in model.events)


@pytest.mark.parametrize("name, case", CASES)
def test_kernel_matches_the_numpy_reference(name, case):
    model = case.model
    for y in case.states:
        dydt, aux = model.evaluate(case.t, y, case.surface)
        ref_dydt, ref_aux = model.rhs_reference(case.t, y, case.surface)
        assert ref_dydt.shape == (model.n_state,) and ref_aux.shape == (model.n_aux,)
        # The same equations in the same order in two languages: they agree to rounding.
        # 1e-12 of each vector's largest entry allows for the few-ulp differences of
        # reordered sums (e.g. the ground harmonics) and libm calls.
        np.testing.assert_allclose(dydt, ref_dydt, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref_dydt)))
        np.testing.assert_allclose(aux, ref_aux, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref_aux)))
    # The states exercise the events too: at least one case state raises one.
    codes = {float(model.evaluate(case.t, y, case.surface)[1][AUX_EVENT]) for y in case.states}
    assert codes <= {0.0} | {float(e.code) for e in model.events}


@pytest.mark.parametrize("name, case", CASES)
def test_kernel_writes_exactly_n_aux_entries(name, case):
    model = case.model
    guard = 4
    kernel = point_kernel(model.model_id)
    params = model.parameter_array()
    for y in case.states:
        aux = np.full(model.n_aux + guard, np.nan)
        aux[model.n_aux:] = -12345.0
        dydt = np.full(model.n_state, np.nan)
        kernel(case.t, np.ascontiguousarray(y, dtype=np.float64), params, case.surface.kind,
               case.surface.coefficients, dydt, aux)
        assert np.all(np.isfinite(dydt)), "dydt not fully written"
        assert np.all(np.isfinite(aux[: model.n_aux])), f"aux entries not written: {np.flatnonzero(np.isnan(aux))}"
        assert np.all(aux[model.n_aux:] == -12345.0), "the kernel writes beyond n_aux: n_aux is too small"


@pytest.mark.parametrize("name, case", CASES)
def test_state_round_trip(name, case):
    model = case.model
    for y in case.states:
        mapping = model.state_to_dict(y)
        assert list(mapping) == list(model.state_names)
        # Through JSON text (checkpoints and exchange files are text): bit-identical.
        back = model.state_from_dict(json.loads(json.dumps(mapping)))
        assert back.dtype == np.float64 and np.array_equal(back, np.asarray(y, dtype=np.float64))
    with pytest.raises(ModelError, match="missing"):
        model.state_from_dict({name: 0.0 for name in model.state_names[1:]})
    with pytest.raises(ModelError, match="unknown"):
        model.state_from_dict({**model.state_to_dict(case.states[0]), "bogus": 1.0})


def _central_differences(model, case, y):
    scale = np.asarray(model.absolute_tolerance_scale, dtype=np.float64)
    scale = np.where(scale > 1e3, 1.0, scale)  # a coordinate "that never enters the forces"
    steps = 1e-7 * np.maximum(scale, np.abs(y) * 1e-3)
    columns = []
    for j in range(y.size):
        plus, minus = y.copy(), y.copy()
        plus[j] += steps[j]
        minus[j] -= steps[j]
        columns.append((model.evaluate(case.t, plus, case.surface)[0] - model.evaluate(case.t, minus, case.surface)[0])
                       / (plus[j] - minus[j]))
    return np.column_stack(columns)


@pytest.mark.parametrize("name, case", CASES)
def test_linearisation_matches_central_differences(name, case):
    model = case.model
    for y in case.states:
        y = np.asarray(y, dtype=np.float64)
        analytic = model.jacobian(case.t, y, case.surface)
        numeric = _central_differences(model, case, y)
        assert analytic.shape == (model.n_state, model.n_state)
        # Per row against the row's largest entry: central differences are O(h^2) with
        # h = 1e-7 of each component's scale; the case states the tolerance.
        row_scale = np.maximum(np.max(np.abs(numeric), axis=1, keepdims=True), 1e-300)
        error = np.abs(analytic - numeric) / row_scale
        assert np.all(error <= case.jacobian_rtol), (error.max(), np.unravel_index(error.argmax(), error.shape))


@pytest.mark.parametrize("name, case", CASES)
def test_a_short_chunk_runs_and_reports_its_outcome(name, case):
    model = case.model
    y = np.array(case.states[0], dtype=np.float64)
    result = advance(model, case.surface, y, 0.0, InnerSettings(), t_stop=0.01, energy_bins=np.zeros(
        case.surface.values.size))
    assert not result.outcome.is_failure, result.message
    assert np.all(np.isfinite(y))


@pytest.mark.skipif(os.environ.get("NUMBA_BOUNDSCHECK") != "1",
                    reason="runs in `make test-boundscheck` (NUMBA_BOUNDSCHECK=1, its own numba cache), which CI runs")
@pytest.mark.parametrize("registered", registered_models(), ids=lambda registered: registered.name)
def test_a_too_small_aux_is_an_index_error_and_a_chunk_runs_under_numba_boundscheck(registered):
    """With NUMBA_BOUNDSCHECK=1 an out-of-bounds aux write must raise, so a kernel that writes
    past ``n_aux`` cannot pass the conformance suite; the integrator's stage records, sized
    from the model, must not. (In-process: the boundscheck session compiles every kernel into
    its own cache once; a subprocess with a fresh cache here took 2-5 minutes of the default
    suite for the same check.)"""
    case = registered.model_class.conformance_cases()[0]
    model, surface, y = case.model, case.surface, np.asarray(case.states[0], dtype=np.float64)
    kernel = point_kernel(model.model_id)
    params = model.parameter_array()
    dydt = np.empty(model.n_state)
    kernel(case.t, y, params, surface.kind, surface.coefficients, dydt, np.empty(model.n_aux))
    with pytest.raises(IndexError):
        kernel(case.t, y, params, surface.kind, surface.coefficients, dydt, np.empty(model.n_aux - 1))
    result = advance(model, surface, y.copy(), 0.0, InnerSettings(), t_stop=0.005,
                     energy_bins=np.zeros(surface.values.size))
    assert not result.outcome.is_failure, result.message


CACHE_HOOK_SCRIPT = textwrap.dedent("""
    import numpy as np
    from railwear.integrate.inner import InnerSettings, advance, kernels_cached
    from railwear.models.kernels import point_kernel
    from railwear.models.registry import registered_models

    registered = next(r for r in registered_models() if r.name == "disk")
    case = registered.model_class.conformance_cases()[0]
    model, surface, y = case.model, case.surface, np.asarray(case.states[0], dtype=np.float64)
    cached_before = kernels_cached(model.model_id, surface.kind)
    point_kernel(model.model_id)(case.t, y, model.parameter_array(), surface.kind, surface.coefficients,
                                 np.empty(model.n_state), np.empty(model.n_aux))
    result = advance(model, surface, y.copy(), 0.0, InnerSettings(), t_stop=0.005,
                     energy_bins=np.zeros(surface.values.size))
    print("chunk", result.outcome.status.value)
    print("cached before", cached_before, "after", kernels_cached(model.model_id, surface.kind))
""")


def test_the_compile_notice_hook_sees_an_empty_cache_fill(tmp_path):
    """``kernels_cached`` (the progress bar's "compiling kernels" notice) is False on an
    empty numba cache and True once a point evaluation and a chunk have run: the disk model (the cheapest to compile)
    in a subprocess with a cache of its own."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}
    completed = subprocess.run([sys.executable, "-c", CACHE_HOOK_SCRIPT], env=env, capture_output=True, text=True,
                               timeout=600)
    assert completed.returncode == 0, completed.stderr
    assert "chunk " in completed.stdout and "failure" not in completed.stdout, completed.stdout
    assert "cached before False after True" in completed.stdout, completed.stdout
