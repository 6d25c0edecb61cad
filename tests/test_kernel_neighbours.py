"""Issue 2, tests 5 and 10 (margin): the cell grid and near-neighbour list against an
all-pairs search, across the periodic boundaries and after strong deformation; no contact is
ever missed during a run; the neighbour margin changes results only at round-off."""

import numpy as np
import pytest

import kernel_samples as samples
import reference
from floedem import Phase, run_phase, time_step
from test_kernel_reference import law_of
from floedem._kernel import refresh_neighbours

D = samples.MEAN_D


def all_pairs(x, radius, cell, margin):
    """Every pair i < j whose minimum-image centre distance is below r_i + r_j + margin, with
    its separation vector x_j - x_i (minimum image)."""
    i, j = np.triu_indices(len(radius), 1)
    sep = x[j] - x[i]
    sep -= cell * np.round(sep / cell)
    near = np.sum(sep**2, axis=1) < (radius[i] + radius[j] + margin) ** 2
    return {(int(a), int(b)): s for a, b, s in zip(i[near], j[near], sep[near])}


def check_list(d, want, exact=True):
    """The kernel's list (a state dict) holds the pairs of ``want`` with the right image
    shifts; with exact=False it may hold more (a skin), never fewer."""
    pairs = d["pairs"]
    assert pairs.dtype == np.int32 and pairs.ndim == 2 and pairs.shape[1] == 2
    assert np.all(pairs[:, 0] < pairs[:, 1])
    keys = pairs[:, 0].astype(np.int64) * 2**32 + pairs[:, 1]
    assert np.all(np.diff(keys) > 0)  # sorted by (i, j), unique
    got = {(int(a), int(b)): k for k, (a, b) in enumerate(pairs)}
    if exact:
        assert set(got) == set(want)
    else:
        missing = set(want) - set(got)
        assert not missing, f"{len(missing)} contacts missing from the list: {sorted(missing)[:5]}"
    x, cell, shifts = d["x"], d["cell"], d["shifts"]
    for pair, sep in want.items():
        i, j = pair
        k = got[pair]
        kernel_sep = x[j] - x[i] + shifts[k] * cell
        np.testing.assert_allclose(kernel_sep, sep, rtol=0, atol=1e-12)


CELLS = {
    "square, grid": ((0.8, 0.8), 300),
    "square, all-pairs fallback": ((0.19, 0.19), 14),
    "long, grid": ((2.4, 0.3), 350),
    "deformed 1:8, mixed": ((1.6, 0.2), 150),
    "deformed 8:1, mixed": ((0.2, 1.6), 150),
}


@pytest.mark.parametrize("cell,n", CELLS.values(), ids=CELLS.keys())
@pytest.mark.parametrize("margin", [1e-4, 5e-3, 0.02])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_refresh_matches_all_pairs(cell, n, margin, seed):
    """Random dense samples (deep overlaps, area fraction 0.9): the list holds exactly the
    pairs within r_i + r_j + margin under the minimum image."""
    state = samples.uniform(n, cell, seed)
    assert min(cell) >= 2 * (2 * state.radius.max() + margin)
    want = all_pairs(state.x, state.radius, state.cell, margin)
    d = refresh_neighbours(state.to_kernel(), margin)
    check_list(d, want)
    assert len(want) > n  # dense: many pairs, many across the boundaries
    assert np.any(d["shifts"] != 0)  # pairs across the periodic boundaries


@pytest.mark.parametrize("seed", [3, 4])
def test_refresh_wraps_positions_outside_the_cell(seed):
    """Positions up to a cell outside (as a continued run may hold them) are wrapped into
    [0, L) and give the same list."""
    state = samples.uniform(300, (0.8, 0.6), seed)
    rng = np.random.default_rng(seed)
    out = state.copy()
    out.x = state.x + rng.integers(-1, 2, state.x.shape) * state.cell
    margin = 0.005
    d = refresh_neighbours(out.to_kernel(), margin)
    assert np.all((d["x"] >= 0) & (d["x"] < state.cell))
    np.testing.assert_allclose(d["x"], state.x, rtol=0, atol=1e-15)
    check_list(d, all_pairs(state.x, state.radius, state.cell, margin))


def test_refresh_carries_the_contact_history():
    state = samples.uniform(300, (0.8, 0.8), 5)
    margin = 0.01
    d = refresh_neighbours(state.to_kernel(), margin)
    rng = np.random.default_rng(5)
    d["ft"] = rng.normal(size=len(d["ft"]))
    d["fstate"] = rng.integers(0, 3, len(d["ft"])).astype(np.int8)
    old = {(int(a), int(b)): (f, s) for (a, b), f, s in zip(d["pairs"], d["ft"], d["fstate"])}
    d["x"] = d["x"] + rng.normal(0, 0.2 * margin, d["x"].shape)  # some pairs come, some go
    e = refresh_neighbours(d, margin)
    new = {(int(a), int(b)): (f, s) for (a, b), f, s in zip(e["pairs"], e["ft"], e["fstate"])}
    kept = set(old) & set(new)
    assert len(kept) > 0.9 * len(old) and set(new) - set(old) and set(old) - set(new)
    for pair in kept:
        assert new[pair] == old[pair]
    for pair in set(new) - set(old):
        assert new[pair] == (0.0, 0)
    np.testing.assert_array_equal(e["disp"], 0.0)
    np.testing.assert_array_equal(e["growth"], 1.0)


STRAINS = {"pure shear": (20.0, -20.0), "uniaxial": (25.0, 0.0), "divergence": (-15.0, -10.0),
           "convergence": (12.0, 12.0)}


@pytest.mark.parametrize("rate", STRAINS.values(), ids=STRAINS.keys())
@pytest.mark.parametrize("margin", [0.002, 0.1])
def test_no_contact_missed_after_strong_deformation(rate, margin):
    """Along a run that deforms the cell by about 30 to 50 %, the list held at the end of
    each phase covers every pair in contact at the current positions (and the pairs within
    the skin at the last refresh)."""
    state = samples.dense(12, 12, seed=7, speed=0.3, spin=20.0)
    phase = Phase(duration=2e-3, interval=1e-3, strain_rate=rate, kv=100.0, pstar=0.5, mu=0.5,
                  margin=margin)
    refreshes = 0
    for _ in range(12):
        state, res = run_phase(state, phase)
        refreshes += res.refreshes
        d = state.to_kernel()
        check_list(d, all_pairs(state.x, state.radius, state.cell, 0.0), exact=False)
    stretch = state.cell / samples.dense(12, 12, seed=7).cell
    assert np.max(np.abs(np.log(stretch))) > 0.25
    assert refreshes > (100 if margin < 0.01 else 5)


@pytest.mark.parametrize("law", ["viscous_plastic", "elastic"])
@pytest.mark.parametrize("seed", [8, 9])
def test_margin_changes_results_only_at_round_off(law, seed):
    """The skin sets how often the list is rebuilt, never which contacts act: every margin
    gives the same stresses and final state to 1e-12 relative."""
    state = samples.dense(10, 10, seed=seed, speed=0.3, spin=20.0)
    kw = (dict(kv=100.0, pstar=0.5) if law == "viscous_plastic"
          else dict(law="elastic", kn=2e3, cn=0.01, safety_factor=0.2))
    runs = {}
    for margin in (0.005, 0.02, 0.1, 0.3, 1.0):
        phase = Phase(duration=5e-3, interval=1e-3, strain_rate=(15.0, -10.0), mu=0.5,
                      margin=margin, **kw)
        runs[margin] = run_phase(state, phase)
    base_state, base = runs[0.1]
    scale = np.max(np.abs(base.intervals["stress"]))
    vmax, wmax = np.max(np.abs(base_state.v)), np.max(np.abs(base_state.omega))
    for margin, (out, res) in runs.items():
        assert res.steps == base.steps
        for k in ("stress", "stress_normal", "stress_tangential"):
            np.testing.assert_allclose(res.intervals[k], base.intervals[k], rtol=0,
                                       atol=1e-12 * scale, err_msg=f"margin {margin}: {k}")
        np.testing.assert_array_equal(res.intervals["contacts"], base.intervals["contacts"])
        d = out.x - base_state.x
        d -= out.cell * np.round(d / out.cell)
        assert np.max(np.abs(d)) <= 1e-12 * D
        np.testing.assert_allclose(out.v, base_state.v, rtol=0, atol=1e-12 * vmax)
        np.testing.assert_allclose(out.omega, base_state.omega, rtol=0, atol=1e-12 * wmax)
    counts = [res.refreshes for _, res in runs.values()]
    assert counts[0] > 5 and counts == sorted(counts, reverse=True)


@pytest.mark.parametrize("old,new", [(0.005, 1.0), (0.02, 0.3), (0.3, 0.02), (0.1, 0.1)])
def test_continuing_with_another_margin_misses_no_contact(old, new):
    """A state whose list was built with one margin, continued with another (a sample relaxed
    with one skin, an experiment run with another): per-step contacts still equal the
    all-pairs reference (the split runs of test_kernel_state keep the margin and the bits)."""
    state = samples.dense(10, 10, seed=10, speed=0.5, spin=20.0)
    kw = dict(strain_rate=(30.0, -30.0), mu=0.5, kv=100.0, pstar=1.0)
    mid, _ = run_phase(state, Phase(duration=2e-4, interval=1e-4, margin=old, **kw))
    phase = Phase(duration=1e-3, interval=1e-3 / 50, margin=new, **kw)
    dt, _, interval_steps, n_intervals = time_step(mid, phase)
    ref = reference.Reference.from_state(mid)
    want = ref.run(law_of(phase, dt), n_intervals, interval_steps)
    out, res = run_phase(mid, phase)
    np.testing.assert_array_equal(res.intervals["contacts"], want["contacts"])
    scale = np.max(np.abs(want["stress"]))
    np.testing.assert_allclose(res.intervals["stress"], want["stress"], rtol=0,
                               atol=1e-10 * scale)
