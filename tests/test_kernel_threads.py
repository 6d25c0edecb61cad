"""One phase on T threads (Phase.threads, kernel/cpp/Threaded.h) gives bitwise the results of
one thread, on every instruction-set path, for the explicit viscous-plastic law, the elastic
preparation law (its energy balance included) and the implicit scheme, across neighbour
refreshes and snapshots; a bad thread count is refused early, naming the value."""

import dataclasses

import numpy as np
import pytest

import kernel_samples as samples
from floedem import Phase, _kernel, run_phase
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
