"""The kernel's instruction-set paths (scalar, AVX2,
AVX-512, picked at run time; FLOEDEM_SIMD forces one) give bitwise the same results, for every
force law, with and without friction, across neighbour refreshes, snapshots and failures."""

import dataclasses
import re
import shutil
import subprocess

import numpy as np
import pytest

import kernel_samples as samples
from floedem import InstabilityError, Phase, State, _kernel, run_phase

PATHS = _kernel.simd_paths()
SIMD = [p for p in PATHS if p != "scalar"]

PHASES = {
    "viscous-plastic": dict(kv=100.0, pstar=0.05, mu=0.5, strain_rate=(20.0, -10.0)),
    "viscous-plastic, mu = 0": dict(kv=2000.0, pstar=0.05, mu=0.0, strain_rate=(0.02, 0.01)),
    "viscous-plastic, kv = 25": dict(kv=25.0, pstar=0.00625, mu=1.0, strain_rate=(0.02, -0.02)),
    "elastic": dict(law="elastic", kn=2e3, cn=0.01, mu=0.3, strain_rate=(10.0, 10.0),
                    safety_factor=0.2),
    "elastic, servo and drag": dict(law="elastic", kn=2e3, cn=0.01, mu=0.0, drag=50.0,
                                    strain_rate=(30.0, 30.0), servo_pressure=5.0,
                                    safety_factor=0.2),
    "elastic, friction, servo and drag": dict(law="elastic", kn=2e3, cn=0.0, mu=0.5, drag=20.0,
                                              strain_rate=(30.0, 30.0), servo_pressure=5.0,
                                              safety_factor=0.2),
}

# sizes that leave remainders for the scalar code after the blocks of 8 (disks and pairs),
# one of whole blocks, and one below a single block
SIZES = {"132 disks": (12, 11, None), "90 disks": (10, 9, None), "16 disks": (4, 4, None),
         "7 disks": (4, 4, 7)}


def sample(size, seed):
    nx, ny, keep = SIZES[size]
    s = samples.dense(nx, ny, seed=seed, speed=0.2, spin=10.0)
    if keep is not None:
        s = State.from_disks(s.x[:keep], s.radius[:keep], s.cell, v=s.v[:keep],
                             omega=s.omega[:keep])
    return s


def run_on(path, monkeypatch, state, phase):
    monkeypatch.setenv("FLOEDEM_SIMD", path)
    assert _kernel.simd_path() == path
    return run_phase(state, phase)


def assert_same_bits(a, b, what):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, what
    assert a.tobytes() == b.tobytes(), f"{what} differs in its bits"


def assert_same_run(ref, got):
    (s0, r0), (s1, r1) = ref, got
    for f in dataclasses.fields(State):
        x, y = getattr(s0, f.name), getattr(s1, f.name)
        if isinstance(x, np.ndarray):
            assert_same_bits(x, y, f"state.{f.name}")
        else:
            assert x == y, f"state.{f.name}: {x!r} != {y!r}"
    assert set(r0.intervals) == set(r1.intervals)
    for k in r0.intervals:
        assert_same_bits(r0.intervals[k], r1.intervals[k], f"interval {k}")
    assert (r0.steps, r0.refreshes, r0.dt, r0.status) == (r1.steps, r1.refreshes, r1.dt, r1.status)
    assert len(r0.snapshots) == len(r1.snapshots)
    for a, b in zip(r0.snapshots, r1.snapshots):
        for k in a:
            assert_same_bits(a[k], b[k], f"snapshot {k}")


def test_paths_are_listed_and_selected(monkeypatch):
    assert PATHS[0] == "scalar" and set(PATHS) <= {"scalar", "avx2", "avx512"}
    monkeypatch.delenv("FLOEDEM_SIMD", raising=False)
    assert _kernel.simd_path() == PATHS[-1]  # the widest by default
    monkeypatch.setenv("FLOEDEM_SIMD", "auto")
    assert _kernel.simd_path() == PATHS[-1]
    for p in PATHS:
        monkeypatch.setenv("FLOEDEM_SIMD", p)
        assert _kernel.simd_path() == p
    monkeypatch.setenv("FLOEDEM_SIMD", "sse9")
    with pytest.raises(ValueError, match="FLOEDEM_SIMD"):
        _kernel.simd_path()
    with pytest.raises(ValueError, match="FLOEDEM_SIMD"):
        run_phase(samples.dense(4, 4, seed=1), Phase(duration=1e-4, interval=1e-4))


@pytest.mark.skipif(not SIMD, reason="this CPU has no AVX2 or AVX-512")
@pytest.mark.parametrize("path", SIMD)
@pytest.mark.parametrize("size", SIZES)
@pytest.mark.parametrize("law", PHASES)
def test_every_path_gives_the_scalar_bits(path, size, law, monkeypatch):
    """Dense, moving, spinning disks under strong deformation (so the list is refreshed
    during the run), a snapshot at a step of its own, then a second phase from the returned
    state: every array and every interval value bit for bit as on the scalar path."""
    state = sample(size, 61)
    phase = Phase(duration=4e-3, interval=1e-3, margin=0.02, snapshot_times=(1.5e-3,),
                  **PHASES[law])
    ref = run_on("scalar", monkeypatch, state, phase)
    got = run_on(path, monkeypatch, state, phase)
    assert_same_run(ref, got)
    if state.n > 8:
        assert ref[1].refreshes >= 1 and ref[0].pairs.shape[0] > 8
        assert np.count_nonzero(ref[1].intervals["contacts"]) > 0
    # continued from the returned state (contact history and list bookkeeping carried over)
    assert_same_run(run_on("scalar", monkeypatch, ref[0], phase),
                    run_on(path, monkeypatch, got[0], phase))


@pytest.mark.skipif(not SIMD, reason="this CPU has no AVX2 or AVX-512")
@pytest.mark.parametrize("path", SIMD)
def test_a_prepared_sample_gives_the_scalar_bits(path, small_stages, monkeypatch):
    """A relaxed, jammed sample under the paper's pure shear (kv = 100, mu = 0.5)."""
    state = small_stages["relax"].state.copy()
    phase = Phase(duration=0.01, interval=0.002, strain_rate=(0.02, -0.02), kv=100.0, mu=0.5)
    ref = run_on("scalar", monkeypatch, state, phase)
    assert_same_run(ref, run_on(path, monkeypatch, state, phase))
    assert np.all(ref[1].intervals["failing_fraction"] > 0)


@pytest.mark.skipif(not SIMD, reason="this CPU has no AVX2 or AVX-512")
@pytest.mark.parametrize("path", SIMD)
@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_every_path_fails_at_the_same_step_and_disk(path, mu, monkeypatch):
    """The elastic phase far past its stable step: the same InstabilityError on every path."""
    state = samples.dense(9, 8, seed=62, spacing=0.97, jitter=0.05, speed=0.01)
    phase = Phase(duration=0.5, interval=0.05, law="elastic", kn=1e3, cn=0.0, mu=mu, ks=1e3,
                  safety_factor=20.0)
    errors = []
    for p in ("scalar", path):
        with pytest.raises(InstabilityError) as err:
            run_on(p, monkeypatch, state, phase)
        errors.append((err.value.step, err.value.disk, err.value.time, err.value.what))
    assert errors[0] == errors[1]


@pytest.mark.skipif(not SIMD, reason="this CPU has no AVX2 or AVX-512")
@pytest.mark.parametrize("path", SIMD)
def test_coincident_centres_fail_on_every_path(path, monkeypatch):
    state = samples.dense(6, 6, seed=63)
    state.x[20] = state.x[7]  # inside a block of eight pairs on the SIMD paths
    phase = Phase(duration=1e-3, interval=1e-3)
    for p in ("scalar", path):
        with pytest.raises(InstabilityError, match="coincident centres"):
            run_on(p, monkeypatch, state, phase)


def test_no_fused_multiply_add_in_the_extension():
    """Every path does the same IEEE operations: no FMA instruction may appear anywhere in
    the compiled kernel (the SIMD translation units are built with -mavx2 / -mavx512f, which
    would allow the compiler to contract a * b + c)."""
    objdump = shutil.which("objdump")
    if objdump is None:
        pytest.skip("objdump not available")
    out = subprocess.run([objdump, "-d", "--no-show-raw-insn", _kernel.__file__],
                         capture_output=True, text=True, check=True).stdout
    assert len(out) > 10000
    fma = re.findall(r"^\s*[0-9a-f]+:\s+(vf(?:n)?m(?:add|sub)\S*)", out, flags=re.M)
    assert not fma, f"FMA instructions in the kernel: {sorted(set(fma))[:5]}"
