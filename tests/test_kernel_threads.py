"""One phase on T threads (Phase.threads, kernel/cpp/Threaded.h) gives bitwise the results of
one thread, on every instruction-set path, for the explicit viscous-plastic law, the elastic
preparation law (its energy balance included) and the implicit scheme, across neighbour
refreshes and snapshots; a bad thread count is refused early, naming the value."""

import dataclasses

import numpy as np
import pytest

import kernel_samples as samples
from floedem import Phase, State, _kernel, run_phase
from floedem.runs.experiment import Experiment
from floedem.workflow.programme import job_threads
from test_kernel_simd import assert_same_run

PATHS = _kernel.simd_paths()

# 840 disks: three threads of at least 256 disks each (kernel/cpp/Threaded.h)
N_X, N_Y = 30, 28

PHASES = {
    "viscous-plastic": dict(kv=100.0, pstar=0.05, mu=0.5, strain_rate=(20.0, -10.0),
                            duration=2e-3, interval=5e-4, snapshot_times=(1e-3,)),
    "viscous-plastic, mu = 0": dict(kv=2000.0, pstar=0.05, mu=0.0, strain_rate=(0.02, 0.01),
                                    duration=1e-3, interval=5e-4),
    "elastic": dict(law="elastic", kn=2e3, cn=0.01, mu=0.3, drag=20.0, strain_rate=(10.0, 10.0),
                    safety_factor=0.2, servo_pressure=5.0, duration=0.02, interval=5e-3),
    "implicit": dict(scheme="implicit", kv=2000.0, pstar=0.05, mu=0.5,
                     strain_rate=(20.0, -10.0), duration=4e-3, interval=1e-3,
                     snapshot_times=(2e-3,)),
}


@pytest.fixture(scope="module")
def state():
    return samples.dense(N_X, N_Y, seed=3, speed=0.2, spin=10.0)


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("name", PHASES)
def test_every_thread_count_gives_the_bits_of_one(name, path, state, monkeypatch):
    monkeypatch.setenv("FLOEDEM_SIMD", path)
    phase = Phase(**PHASES[name])
    ref = run_phase(state, phase)
    assert np.mean(ref[1].intervals["contacts"]) > 0.5 * state.n  # a contact network
    if name == "viscous-plastic":
        assert ref[1].refreshes > 1
    for threads in (2, 3):
        assert_same_run(ref, run_phase(state, dataclasses.replace(phase, threads=threads)))


def shuffled(s, seed):
    """The sample with its disks numbered at random: most disks then have listed pairs in
    several threads' ranges of the pair list (their forces kept and added after the earlier
    ranges', kernel/cpp/Threaded.h)."""
    p = np.random.default_rng(seed).permutation(s.n)
    return State.from_disks(s.x[p], s.radius[p], s.cell, v=s.v[p], omega=s.omega[p])


def ranges_of_each_disk(s, threads):
    """How many of ``threads`` equal ranges of the pair list (the first step's) hold a pair
    of each disk."""
    np_ = s.pairs.shape[0]
    edges = [(np_ * t // threads) & ~7 for t in range(threads)] + [np_]
    seen = np.zeros((s.n, threads), dtype=bool)
    for t in range(threads):
        seen[s.pairs[edges[t]:edges[t + 1]].ravel(), t] = True
    return seen.sum(axis=1)


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("name", ["viscous-plastic", "elastic"])
def test_a_disk_in_many_ranges_keeps_its_sums_order(name, path, monkeypatch):
    monkeypatch.setenv("FLOEDEM_SIMD", path)
    state = shuffled(samples.dense(48, 44, seed=5, speed=0.2, spin=10.0), seed=6)  # 2112 disks
    phase = Phase(**PHASES[name])
    ref = run_phase(state, phase)
    assert np.max(ranges_of_each_disk(ref[0], 8)) >= 3
    for threads in (2, 5, 8):
        assert_same_run(ref, run_phase(state, dataclasses.replace(phase, threads=threads)))


@pytest.mark.parametrize("path", PATHS)
def test_fewer_pairs_than_threads_and_empty_ranges(path, monkeypatch):
    monkeypatch.setenv("FLOEDEM_SIMD", path)
    d = samples.MEAN_D
    gas = samples.hexagonal(32, 32, 2.5 * d, d)  # 1024 disks, none listed with another
    gas.v = np.random.default_rng(7).normal(0.0, 0.05, gas.v.shape)
    phase = Phase(**PHASES["viscous-plastic"])
    few = gas.copy()
    few.x[[1, 40]] = few.x[[0, 39]] + [0.9 * d, 0.0]  # two pairs in contact
    for s, listed in ((gas, 0), (few, 2)):
        ref = run_phase(s, phase)
        assert ref[0].pairs.shape[0] == listed
        for threads in (2, 4):
            assert_same_run(ref, run_phase(s, dataclasses.replace(phase, threads=threads)))


def test_the_serial_measurement_aid_gives_the_same_bits(state, monkeypatch):
    phase = Phase(**PHASES["viscous-plastic"])
    ref = run_phase(state, phase)
    monkeypatch.setenv("FLOEDEM_THREADS_SERIAL", "1")
    assert_same_run(ref, run_phase(state, dataclasses.replace(phase, threads=3)))


def test_a_small_cell_asks_for_more_threads_than_it_uses(monkeypatch):
    small = samples.dense(12, 11, seed=4, speed=0.2, spin=10.0)  # 132 disks: one thread
    phase = Phase(**PHASES["viscous-plastic"])
    assert_same_run(run_phase(small, phase), run_phase(small, dataclasses.replace(phase, threads=8)))


@pytest.mark.parametrize("bad", [0, -1, 1.5, 2.0, True, "2", None, 10**6])
def test_a_bad_thread_count_is_refused(bad, state):
    with pytest.raises(ValueError, match=r"threads must be a whole number from 1 to 1024, got"):
        run_phase(state, Phase(duration=1e-3, interval=1e-3, threads=bad))
    with pytest.raises(ValueError, match="threads must be"):
        Experiment(threads=bad).validate()


def test_threads_are_no_parameter_of_an_experiment_result():
    assert "threads" not in Experiment(threads=2).attributes()
    assert Experiment(threads=2).phase().threads == 2


def test_the_rules_ask_for_threads_by_cell_size():
    class W:
        def __init__(self, n):
            self.n = str(n)

    config = {"threads": {"large": 2, "from_disks": 4000}}
    assert [job_threads(config, W(n)) for n in (1000, 2000, 3999, 4000, 16000)] == [1, 1, 1, 2, 2]
