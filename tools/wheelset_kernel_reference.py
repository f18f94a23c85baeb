"""Write tests/data/wheelset_kernel_reference.npz: inputs and outputs of the wheelset kernel
(``railwear.models.wheelset_kernel.wheelset_rhs``) to check a rewritten kernel against.

Run with the sources of the kernel to record, e.g. main's at a given commit::

    git -C <repo> archive <commit> src benchmarks configs | tar -x -C /tmp/ref
    PYTHONPATH=/tmp/ref/src python tools/wheelset_kernel_reference.py /tmp/ref <repo>/tests/data/wheelset_kernel_reference.npz

Cases: the wheelset's conformance states (``WheelsetModel.conformance_cases``) and states along
the flange-contact hunting run of benchmarks/bench_wheelset.py (S1002/UIC60, soft primary
suspension, 60 m/s, a 3 mm disturbance; the limit cycle from t = 2 to 2.2 s every 1 ms), there
with Polach (all 201 states) and, at every 5th state, Polach with falling friction, FASTSIM
20 x 20, the elastic normal contact and the spin degree of freedom. Per case the parameter
array, the packed contact table (stored once per distinct table), t, the states and the
kernel's dydt and aux.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np


def main(root: str, out: str) -> None:
    sys.path.insert(0, str(Path(root) / "benchmarks"))
    from bench_wheelset import disturbed, model_with

    from railwear.models import wheelset_kernel as K
    from railwear.wheelset.model import WheelsetModel

    cases = []  # (label, model, t array, state array)
    for case in WheelsetModel.conformance_cases():
        states = np.array(case.states, dtype=float)
        cases.append(("conformance-" + case.label, case.model, np.full(len(states), float(case.t)), states))
    hunting = model_with({"creep": {"law": "polach"}}, 60.0)
    run = hunting.simulate(2.2, disturbed(hunting), 0.001)
    names = ["lateral_displacement", "yaw_angle", "lateral_velocity", "yaw_rate"]
    keep = run.time.values >= 2.0 - 1e-9
    times = run.time.values[keep]
    states = np.stack([run[n].values[keep] for n in names], axis=1)
    cases.append(("hunting-polach", hunting, times, states))
    every = slice(None, None, 5)
    variants = {
        "hunting-polach-falling": {"creep": {"law": "polach-falling"}},
        "hunting-fastsim": {"creep": {"law": "fastsim", "fastsim_nx": 20, "fastsim_ny": 20}},
        "hunting-elastic": {"creep": {"law": "polach"}, "normal": {"contact": "elastic"}},
    }
    for label, overrides in variants.items():
        cases.append((label, model_with(overrides, 60.0), times[every], states[every]))
    spin = model_with({"creep": {"law": "polach"}, "wheelset": {"spin_dof": True,
                       "lateral_stiffness": 1.0e6, "longitudinal_stiffness": 1.0e6}}, 60.0)
    rng = np.random.default_rng(3)
    spin_states = np.column_stack([states[every], rng.uniform(-0.5, 0.5, len(times[every]))])
    cases.append(("hunting-spin-dof", spin, times[every], spin_states))

    data = {}
    tables = {}
    labels = []
    for label, model, t, y in cases:
        params = model.parameter_array()
        table = np.asarray(model.surface.coefficients, dtype=float)
        key = hashlib.sha256(table.tobytes()).hexdigest()[:16]
        tables.setdefault(key, table)
        dydt = np.zeros((len(t), model.n_state))
        aux = np.zeros((len(t), model.n_aux))
        for i in range(len(t)):
            K.wheelset_rhs(float(t[i]), np.ascontiguousarray(y[i]), params, model.surface.kind, table, dydt[i], aux[i])
        data[f"{label}/params"] = params
        data[f"{label}/table"] = np.array(key)
        data[f"{label}/t"] = t
        data[f"{label}/y"] = y
        data[f"{label}/dydt"] = dydt
        data[f"{label}/aux"] = aux
        labels.append(label)
        print(f"{label}: {len(t)} states, table {key}")
    for key, table in tables.items():
        data[f"table/{key}"] = table
    data["labels"] = np.array(labels)
    np.savez_compressed(out, **data)
    print(f"wrote {out} ({Path(out).stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
