"""Issue 11: the census of the contact network at each interval end (overlaps,
unloaded_overlaps, overlap_mean, open_area, open_area_fraction), against analytic cases, the
force the next step computes, an independent NumPy census of the returned state, and a raster
of the void; bitwise the same on every instruction-set path. (The all-pairs reference of
tests/reference.py checks it over many intervals in test_kernel_reference.py.)"""

import numpy as np
import pytest

import kernel_samples as samples
import reference
from floedem import Phase, _kernel, run_phase
from floedem.runs.experiment import Experiment, run_experiment

CENSUS = ("overlaps", "unloaded_overlaps", "overlap_mean", "open_area", "open_area_fraction")
SIMD = [p for p in _kernel.simd_paths() if p != "scalar"]
R = 0.025


def lens_equal(r, d):
    """Overlap of two equal disks of radius r at centre distance d < 2 r."""
    return 2 * r**2 * np.arccos(d / (2 * r)) - 0.5 * d * np.sqrt(4 * r**2 - d**2)


def one_interval(state, duration=3e-6, **kw):
    out, res = run_phase(state, Phase(duration=duration, interval=duration, **kw))
    assert res.n_intervals == 1 and res.steps >= 1
    return out, res.intervals


@pytest.mark.parametrize("sep", [0.049, 0.045, 0.03, 0.0005])
@pytest.mark.parametrize("angle", [0.0, 0.9, np.pi / 2])
@pytest.mark.parametrize("centre", ["middle", "across the edge"])
def test_two_equal_disks_at_rest(sep, angle, centre):
    """At rest without strain the disks stay put and carry no force: one unloaded overlap of
    depth 2 r - d and the lens area 2 r^2 acos(d / 2r) - (d / 2) sqrt(4 r^2 - d^2)."""
    where = None if centre == "middle" else (0.001, 0.4999)
    s = samples.two_disks(sep, angle, r=(R, R), centre=where)
    out, iv = one_interval(s)
    np.testing.assert_array_equal(out.x, s.x)
    area = 0.25
    open_area = area - 2 * np.pi * R**2 + lens_equal(R, sep)
    assert iv["overlaps"].tolist() == [1] and iv["unloaded_overlaps"].tolist() == [1]
    assert iv["overlaps"].dtype == np.int64
    assert iv["overlap_mean"][0] == pytest.approx((2 * R - sep) / (2 * R), rel=1e-12)
    assert iv["open_area"][0] == pytest.approx(open_area, rel=1e-13)
    assert iv["open_area_fraction"][0] == pytest.approx(open_area / area, rel=1e-13)


@pytest.mark.parametrize("sep,r,lens", [
    (0.051, (R, R), 0.0),                          # apart
    (0.05, (R, R), 0.0),                           # touching: not an overlap
    (0.004, (0.025, 0.02), np.pi * 0.02**2),       # the smaller disk inside the larger
])
def test_apart_touching_and_inside(sep, r, lens):
    s = samples.two_disks(sep, 0.3, r=r)
    _, iv = one_interval(s)
    n = int(lens > 0)
    assert iv["overlaps"].tolist() == [n] and iv["unloaded_overlaps"].tolist() == [n]
    assert iv["overlap_mean"][0] == pytest.approx((sum(r) - sep) / sum(r) if n else 0.0)
    want = 0.25 - np.pi * (r[0]**2 + r[1]**2) + lens
    assert iv["open_area"][0] == pytest.approx(want, rel=1e-13)


@pytest.mark.parametrize("a_over_d", [0.999, 0.97, 0.9])
@pytest.mark.parametrize("rate,unloaded", [((0.0, 0.0), 3), ((0.5, 0.5), 0),
                                           ((-0.5, -0.5), 3), ((0.5, -0.5), 2)],
                         ids=["at rest", "convergence", "divergence", "pure shear"])
def test_hexagonal_packing(a_over_d, rate, unloaded):
    """Equal disks of diameter d at lattice spacing a, 0.87 d < a < d: every disk overlaps its
    six neighbours (3 N pairs of depth d - a) and no point lies in three disks, so the void is
    exactly A - N pi r^2 + 3 N lens(a). The forces balance by symmetry, the lattice only
    follows space, and the bonds that separate carry no force: all at rest or diverging, none
    converging, in pure shear (ex = -ey > 0) the bonds at 60 and 120 degrees (n_y^2 > n_x^2)."""
    d = 0.05
    nx, ny = 6, 6
    n = nx * ny
    s = samples.hexagonal(nx, ny, a_over_d * d, d)
    out, iv = one_interval(s, duration=5e-4, strain_rate=rate, kv=100.0, mu=0.5)
    # per disk, at the end: one bond along x and two oblique ones
    ax, hy = out.cell[0] / nx, out.cell[1] / ny
    oblique = np.hypot(ax / 2, hy)
    assert iv["overlaps"].tolist() == [3 * n]
    assert iv["unloaded_overlaps"].tolist() == [unloaded * n]
    lens = n * (lens_equal(d / 2, ax) + 2 * lens_equal(d / 2, oblique))
    depth = ((d - ax) + 2 * (d - oblique)) / 3
    area = out.cell[0] * out.cell[1]
    assert iv["overlap_mean"][0] == pytest.approx(depth / d, rel=1e-9)
    assert iv["open_area"][0] == pytest.approx(area - n * np.pi * (d / 2) ** 2 + lens, rel=1e-9)
    if rate == (0.0, 0.0):
        assert iv["overlap_mean"][0] == pytest.approx(1 - a_over_d, rel=1e-9)


@pytest.mark.parametrize("law", ["viscous_plastic", "elastic"])
@pytest.mark.parametrize("closing,strain,unloaded", [
    (-1e-3, 0.0, 1),    # moving apart
    (1e-3, 0.0, 0),     # approaching
    (0.0, -1.0, 1),     # at rest, space diverging: the pair separates while it overlaps
    (0.0, 1.0, 0),      # at rest, space converging
])
def test_separating_overlaps_carry_no_force(law, closing, strain, unloaded):
    """Two overlapping heavy disks (so their velocities barely change): under the viscous
    law a separating pair carries no force; under the elastic law with a strong dashpot
    (kn overlap < cn times the separating speed) neither does it."""
    sep, angle = 0.045, 0.4
    s = samples.two_disks(sep, angle, r=(R, R), heavy=1e6)
    n = np.array([np.cos(angle), np.sin(angle)])
    s.v = np.stack([0.5 * closing * n, -0.5 * closing * n])
    kw = (dict(kv=100.0) if law == "viscous_plastic" else dict(law="elastic", kn=1.0, cn=1e3))
    out, iv = one_interval(s, strain_rate=(strain, strain), **kw)
    assert iv["overlaps"].tolist() == [1]
    assert iv["unloaded_overlaps"].tolist() == [unloaded]


def test_elastic_overlap_without_damping_is_always_loaded():
    s = samples.two_disks(0.045, 1.0, r=(R, R), heavy=1e6)
    s.v = np.array([[-1.0, 0.0], [1.0, 0.0]])  # flying apart
    _, iv = one_interval(s, law="elastic", kn=10.0, cn=0.0)
    assert iv["overlaps"].tolist() == [1] and iv["unloaded_overlaps"].tolist() == [0]


@pytest.mark.parametrize("kw", [
    dict(strain_rate=(30.0, -30.0), kv=100.0, pstar=1.0, mu=0.5),
    dict(strain_rate=(-20.0, -10.0), kv=100.0, pstar=1.0, mu=0.0),
    dict(law="elastic", kn=2e3, cn=0.05, mu=0.3, strain_rate=(30.0, 30.0), servo_pressure=5.0,
         safety_factor=0.2),
], ids=["viscous-plastic shear", "viscous-plastic divergence", "elastic servo"])
@pytest.mark.parametrize("seed", [31, 32])
def test_census_is_the_next_steps_contact_network(kw, seed):
    """The census counts the pairs that the next step finds in contact, and as unloaded those
    to which it gives no normal force (its recorded network, step 0 of a continued phase)."""
    state = samples.dense(8, 8, seed=seed, speed=0.3, spin=20.0)
    out, res = run_phase(state, Phase(duration=2e-3, interval=1e-3, margin=0.02, **kw))
    _, nxt = run_phase(out, Phase(duration=1e-6, interval=1e-6, snapshot_times=(0.0,),
                                  margin=0.02, **kw))
    snap = nxt.snapshots[0]
    iv = res.intervals
    assert iv["overlaps"][-1] == len(snap["fn"]) > 0
    assert iv["unloaded_overlaps"][-1] == np.count_nonzero(snap["fn"] == 0.0)


@pytest.mark.parametrize("e_v", [-0.02, -0.076])
def test_census_of_a_prepared_sample_matches_numpy(small_stages, e_v):
    """A relaxed sample under the paper's divergence-run parameters (kv = 2000): the census
    equals an independent all-pairs NumPy census of the returned state."""
    state = small_stages["relax"].state.copy()
    exp = Experiment(kv=2000.0, e_v=e_v, duration=0.004, interval=0.002, safety_factor=0.2)
    phase = exp.phase()
    out, res = run_phase(state, phase)
    ex, ey = phase.strain_rate
    want = reference.Reference.from_state(out).census(
        reference.Law(law="viscous_plastic", ex=ex, ey=ey, kv=phase.kv))
    iv = res.intervals
    assert iv["overlaps"][-1] == want["overlaps"] > 100
    assert iv["unloaded_overlaps"][-1] == want["unloaded_overlaps"] > 0
    assert iv["overlap_mean"][-1] == pytest.approx(want["overlap_mean"], rel=1e-12)
    assert iv["open_area"][-1] == pytest.approx(want["open_area"], rel=1e-11)
    assert iv["open_area_fraction"][-1] == pytest.approx(want["open_area_fraction"], rel=1e-11)


def raster_void(x, radius, cell, pixels):
    """Fraction of pixel centres (a pixels x pixels grid over the cell) that no disk covers."""
    h = cell / pixels
    covered = np.zeros((pixels, pixels), dtype=bool)
    for (cx, cy), r in zip(x, radius):
        ix = np.arange(int(np.floor((cx - r) / h[0])), int(np.ceil((cx + r) / h[0])) + 1)
        iy = np.arange(int(np.floor((cy - r) / h[1])), int(np.ceil((cy + r) / h[1])) + 1)
        px, py = (ix + 0.5) * h[0], (iy + 0.5) * h[1]
        inside = (px[:, None] - cx) ** 2 + (py[None, :] - cy) ** 2 < r * r
        covered[np.ix_(ix % pixels, iy % pixels)] |= inside
    return 1.0 - covered.mean()


def test_open_area_of_a_prepared_sample_matches_a_raster(small_stages):
    """The pairwise lens sum against a 3000 x 3000 raster of the relaxed sample: they agree
    to the raster's resolution, so three-disk overlaps do not matter at its overlaps."""
    out, iv = one_interval(small_stages["relax"].state.copy())
    x = out.x - out.cell * np.floor(out.x / out.cell)
    void = raster_void(x, out.radius, out.cell, 3000)
    assert iv["open_area_fraction"][0] == pytest.approx(void, abs=2e-4)
    assert 0.05 < void < 0.3


@pytest.mark.skipif(not SIMD, reason="this CPU has no AVX2 or AVX-512")
@pytest.mark.parametrize("path", SIMD)
def test_census_of_an_experiment_is_the_same_on_every_path(path, small_stages, monkeypatch):
    """A divergence experiment (kv = 2000, e_v = -0.076) on each path: the census variables
    of the file bit for bit as on the scalar path."""
    exp = Experiment(kv=2000.0, e_v=-0.076, orientation="y", duration=0.006, interval=0.002,
                     safety_factor=0.2)
    runs = {}
    for p in ("scalar", path):
        monkeypatch.setenv("FLOEDEM_SIMD", p)
        assert _kernel.simd_path() == p
        runs[p] = run_experiment(small_stages["relax"], exp)
    for name in CENSUS:
        a, b = runs["scalar"][name].values, runs[path][name].values
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
    assert np.all(runs["scalar"]["unloaded_overlaps"].values > 0)


def test_experiment_file_carries_the_census(small_stages):
    ds = run_experiment(small_stages["relax"], Experiment(duration=0.004, interval=0.002))
    for name in CENSUS:
        assert ds[name].dims == ("interval",), name
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    assert ds["open_area"].attrs["units"] == "m2"
    assert ds["overlaps"].dtype == np.int32  # CF-1.8 has no int64
    area = ds["cell"].values.prod(axis=1)
    np.testing.assert_allclose(ds["open_area_fraction"].values, ds["open_area"].values / area,
                               rtol=1e-15)
    # the void is the cell not covered: at least 1 - area fraction (overlaps count twice there)
    assert np.all(ds["open_area_fraction"].values > 1.0 - ds["area_fraction"].values)
