"""A corrupted or inconsistent sample is refused when it is read, naming the field, and what
the reader would refuse is never written (floedem.data.io): the states the kernel really
writes pass the same checks."""

import numpy as np
import pytest
import xarray as xr

from damaged_files import rewrite, same_sample
from floedem.data import io


def test_a_non_finite_sample_attribute_is_never_written(tmp_path, small_stages):
    sample = small_stages["fill"]
    bad = io.Sample(sample.state, dict(sample.attrs, mu=float("nan")), sample.history)
    with pytest.raises(ValueError, match="'mu'"):
        io.write_sample(bad, tmp_path / "s.nc")
    assert list(tmp_path.iterdir()) == []


def _continued_states(small_stages):
    """Real states the kernel wrote: compaction, relaxation, and runs that deform the cell
    far (pure shear, isotropic convergence, divergence) with several neighbour refreshes."""
    from floedem import run_phase
    from floedem.runs.experiment import Experiment

    out = {"compact": small_stages["compact"].state, "relax": small_stages["relax"].state}
    for name, e_v in (("shear", -0.02), ("convergence", 0.02), ("divergence", -0.1)):
        phase = Experiment(e_v=e_v, duration=0.02, interval=0.01).phase()
        out[name] = run_phase(small_stages["relax"].state.copy(), phase)[0]
    return out


@pytest.fixture(scope="module")
def kernel_states(small_stages):
    return _continued_states(small_stages)


def test_the_kernel_writes_only_shifts_of_one_image(kernel_states):
    """Derivation of the bound: at a neighbour refresh the kernel wraps every disk into the
    cell and takes the minimum image, so each component of a pair's image shift is -1, 0 or 1,
    and it is kept unchanged until the next refresh however far the disks drift. At the
    refresh positions (x - disp) / growth, each listed pair lies within half a cell."""
    for name, s in kernel_states.items():
        assert set(np.unique(s.shifts)) <= {-1, 0, 1}, name
        ref = (s.x - s.disp) / s.growth
        i, j = s.pairs.T
        sep = ref[j] - ref[i] + s.shifts * s.cell / s.growth
        assert np.all(np.abs(sep) <= 0.5 * s.cell / s.growth), name
        assert np.all(s.pairs[:, 0] < s.pairs[:, 1]), name
    assert any(np.any(s.growth != 1) and np.any(s.disp != 0) for s in kernel_states.values())


def test_every_real_state_passes_the_read_checks(tmp_path, small_stages, kernel_states):
    for name, state in kernel_states.items():
        sample = io.Sample(state, dict(small_stages["relax"].attrs), small_stages["relax"].history)
        back = io.read_sample(io.write_sample(sample, tmp_path / f"{name}.nc"))
        assert same_sample(back, sample), name


def _edited(array, index, value):
    a = np.array(array)
    a[index] = value
    return a


def _swap_shift_image(sample):
    """The 0 <-> -1 change of one shift that Fletcher-32 cannot see (0x0000 and 0xffff have the
    same sum modulo 65535): a pair listed with the wrong periodic image."""
    k = int(np.argmax(sample.state.shifts[:, 0] == 0))
    return _edited(sample.state.shifts, (k, 0), -1)


# name -> (stage, how the file is changed, what the error must name)
INCONSISTENT = {
    "shift -16777216": ("relax", lambda s: dict(name="shifts", values=_edited(
        s.state.shifts, (5, 1), -16777216)), "shifts"),
    "shift 2": ("relax", lambda s: dict(name="shifts", values=_edited(s.state.shifts, (0, 0), 2)),
                "shifts"),
    "shift -2": ("compact", lambda s: dict(name="shifts", values=_edited(
        s.state.shifts, (-1, 1), -2)), "shifts"),
    "shift of the wrong image": ("relax", lambda s: dict(name="shifts",
                                                         values=_swap_shift_image(s)), "shifts"),
    "shift wraps in int32": ("relax", lambda s: dict(name="shifts", dtype="i8", values=_edited(
        s.state.shifts.astype(np.int64), (3, 0), 2**32)), "shifts"),
    "shifts as floats": ("relax", lambda s: dict(name="shifts", dtype="f8",
                                                 values=s.state.shifts.astype(float)), "shifts"),
    "pair index N": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, (-1, 1), s.state.n)), "pairs"),
    "pair index -1": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, (0, 0), -1)), "pairs"),
    "pair i > j": ("relax", lambda s: dict(name="pairs", values=s.state.pairs[:, ::-1].copy()),
                   "pairs"),
    "pair i == j": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, (4, 1), s.state.pairs[4, 0])), "pairs"),
    "pair repeated": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, 6, s.state.pairs[5])), "pairs"),
    "pairs unsorted": ("relax", lambda s: dict(name="pairs", values=s.state.pairs[::-1].copy()),
                       "pairs"),
    "pair index wraps in int32": ("relax", lambda s: dict(name="pairs", dtype="i8", values=_edited(
        s.state.pairs.astype(np.int64), (0, 1), 2**32 + int(s.state.pairs[0, 1]))), "pairs"),
    "pairs as floats": ("relax", lambda s: dict(name="pairs", dtype="f8",
                                                values=s.state.pairs.astype(float)), "pairs"),
    "fstate 3": ("relax", lambda s: dict(name="fstate", values=_edited(s.state.fstate, 2, 3)),
                 "fstate"),
    "fstate -1": ("relax", lambda s: dict(name="fstate", values=_edited(s.state.fstate, 2, -1)),
                  "fstate"),
    "fstate wraps in int8": ("relax", lambda s: dict(name="fstate", dtype="i4", values=_edited(
        s.state.fstate.astype(np.int32), 2, 258)), "fstate"),
    "fstate as floats": ("relax", lambda s: dict(name="fstate", dtype="f8",
                                                 values=s.state.fstate.astype(float)), "fstate"),
    "growth 0": ("relax", lambda s: dict(name="growth", values=np.array([0.0, 1.0])), "growth"),
    "growth negative": ("relax", lambda s: dict(name="growth", values=np.array([1.0, -1.0])),
                        "growth"),
    "ft NaN": ("relax", lambda s: dict(name="ft", values=_edited(s.state.ft, 0, np.nan)), "ft"),
    "radius 0": ("relax", lambda s: dict(name="radius", values=_edited(s.state.radius, 1, 0.0)),
                 "radius"),
    "x NaN": ("fill", lambda s: dict(name="x", values=_edited(s.state.x, (3, 1), np.nan)), "x"),
    "x as strings": ("fill", lambda s: dict(name="x", dtype=str, values=s.state.x.astype(
        str).astype(object)), "x"),
    "n_disks against the arrays": ("relax", lambda s: dict(name=None, attrs={"n_disks": 99}),
                                   "n_disks"),
    "n_disks not a number": ("relax", lambda s: dict(name=None, attrs={"n_disks": "100"}),
                             "n_disks"),
    "seed negative": ("relax", lambda s: dict(name=None, attrs={"seed": -1}), "seed"),
    "seed fractional": ("relax", lambda s: dict(name=None, attrs={"seed": 1.5}), "seed"),
    "mu NaN": ("relax", lambda s: dict(name=None, attrs={"mu": np.nan}), "mu"),
    "mu negative": ("relax", lambda s: dict(name=None, attrs={"mu": -0.5}), "mu"),
    "unknown stage": ("relax", lambda s: dict(name=None, attrs={"stage": "relaxed"}), "stage"),
    "relaxed without contacts": ("relax", lambda s: dict(name="pairs", drop=True), "pairs"),
    "fill with contacts": ("compact", lambda s: dict(name=None, attrs={"stage": "fill"}), "fill"),
    "neighbour block incomplete": ("relax", lambda s: dict(name="disp", drop=True), "disp"),
    "time NaN": ("relax", lambda s: dict(name=None, attrs={"time": np.nan}), "time"),
}


@pytest.mark.parametrize("case", INCONSISTENT)
def test_an_inconsistent_sample_is_refused_naming_the_field(tmp_path, small_stages, case):
    stage, change, field = INCONSISTENT[case]
    sample = small_stages[stage]
    path = io.write_sample(sample, tmp_path / "s.nc")
    rewrite(path, **change(sample))
    with pytest.raises(ValueError) as e:
        io.read_sample(path)
    message = str(e.value)
    assert str(path) in message and field in message and "\n" not in message, message


def test_a_boolean_attribute_is_written_as_an_integer(tmp_path, small_stages):
    """netCDF has no boolean: a parameter record's flag (Experiment.step_check, which the
    sensitivity study stores with every field of its Experiment) is written as 0 or 1, not a
    TypeError that loses the variant's runs."""
    from floedem.runs.experiment import Experiment

    ds = xr.Dataset({"x": ("i", np.arange(3.0))},
                    attrs={**Experiment().attributes(), "flag": np.bool_(False)})
    back = io.open_dataset(io.write_atomic(ds, tmp_path / "b.nc"))
    assert back.attrs["step_check"] == 1 and back.attrs["flag"] == 0
    assert type(back.attrs["step_check"]) is not bool
