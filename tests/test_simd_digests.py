"""kernel/tools/simd_digests.py: the digests that compare a kernel build's outputs, bit for bit,
with another build's."""

import copy
import dataclasses
import importlib.util
from pathlib import Path

import numpy as np

import kernel_samples as samples
from floedem import Phase, State, run_phase

TOOL = Path(__file__).resolve().parents[1] / "kernel" / "tools" / "simd_digests.py"
spec = importlib.util.spec_from_file_location("simd_digests", TOOL)
simd_digests = importlib.util.module_from_spec(spec)
spec.loader.exec_module(simd_digests)


def test_a_digest_sees_one_bit_the_dtype_and_the_shape():
    a = np.linspace(0.0, 1.0, 12)
    b = a.copy()
    b.view(np.uint64)[5] ^= 1  # the last bit of one value
    digest = simd_digests._digest
    assert digest(a) == digest(a.copy())
    assert digest(a) != digest(b)
    assert digest(a) != digest(a.reshape(3, 4))
    assert digest(np.zeros(4)) != digest(np.zeros(4, dtype=np.int64))  # the same bytes
    assert digest(a[::2]) == digest(np.ascontiguousarray(a[::2]))


def test_every_output_array_is_digested():
    state = samples.dense(4, 4, seed=5)
    out, res = run_phase(state, Phase(duration=2e-3, interval=1e-3, snapshot_times=(1e-3,)))
    d = simd_digests._arrays(out, res)
    want = {f"state.{f.name}" for f in dataclasses.fields(State)}
    want |= {f"interval.{k}" for k in res.intervals}
    want |= {f"snapshot0.{k}" for k in res.snapshots[0]}
    assert want <= set(d)
    assert len(set(d.values())) > len(res.intervals)  # not all one value


def test_compare_names_what_differs():
    old = {"paths": ["scalar"], "cases": {
        "a": {"digest": "1", "arrays": {"x": "1", "y": "2"}},
        "b": {"digest": "2", "arrays": {"x": "3"}}}}
    assert simd_digests.compare(copy.deepcopy(old), old) == []
    new = copy.deepcopy(old)
    new["cases"]["a"]["arrays"]["y"] = "9"
    del new["cases"]["b"]
    new["cases"]["c"] = {"digest": "4", "arrays": {}}
    assert simd_digests.compare(new, old) == [
        "a: y differ", "b: only in the old digests", "c: only in the new digests"]
    grown = copy.deepcopy(old)
    grown["cases"]["a"]["arrays"]["z"] = "5"  # a new output, the old ones untouched
    assert simd_digests.compare(grown, old) == []
    assert simd_digests.added(grown, old) == ["a: z added"]
    del grown["cases"]["a"]["arrays"]["x"]  # an old output missing is a difference
    assert simd_digests.compare(grown, old) == ["a: x differ"]
