"""Every figure function writes a non-empty PNG of the expected size and a PDF beside it,
from synthetic data in the layouts of the experiment, snapshot and yield-curve files; the
figure table (floedem.workflow.figures) names every figure, and draws each as the workflow does."""

import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from PIL import Image

from floedem import analysis as an
from floedem import plots
from floedem.workflow.figures import FIGURES, made_by

sys.path.insert(0, str(Path(__file__).parent))
from synthetic_studies import synthetic_study  # noqa: E402
from yield_data import PSTAR, ellipse_set, make_experiment  # noqa: E402


def check_figure(paths, name):
    png, pdf = paths
    assert png.suffix == ".png" and pdf == png.with_suffix(".pdf")
    with Image.open(png) as im:
        assert im.size == plots.pixel_size(name)
        a = np.asarray(im.convert("L"), dtype=float)
    assert a.std() > 1.0, "blank image"
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert not list(png.parent.glob(".*.part"))


def snapshot(n=120, seed=0):
    """Disks in a periodic cell with every overlap a contact (minimum image)."""
    rng = np.random.default_rng(seed)
    d = 0.05 * np.sqrt(1.5 - rng.uniform(size=n))
    cell = np.array([0.5, 0.5])
    x = rng.uniform(0, 1, (n, 2)) * cell
    r = d / 2
    pairs, points, normals = [], [], []
    for i in range(n):
        for j in range(i + 1, n):
            dx = x[j] - x[i]
            dx -= cell * np.round(dx / cell)
            dist = np.hypot(*dx)
            if dist < r[i] + r[j]:
                nrm = dx / dist
                pairs.append((i, j))
                normals.append(nrm)
                points.append(x[i] + (r[i] - 0.5 * (r[i] + r[j] - dist)) * nrm)
    pairs = np.array(pairs, dtype=int).reshape(-1, 2)
    points = np.array(points, dtype=float).reshape(-1, 2)
    normals = np.array(normals, dtype=float).reshape(-1, 2)
    fn = np.minimum(rng.uniform(0.2, 1.4, len(pairs)), 1.0) * PSTAR
    ft = rng.uniform(-0.5, 0.5, len(pairs)) * fn
    return xr.Dataset(
        {"x": (("disk", "axis"), x), "radius": ("disk", r), "cell": ("axis", cell),
         "pairs": (("contact", "end"), pairs), "point": (("contact", "axis"), points),
         "normal": (("contact", "axis"), normals), "fn": ("contact", fn),
         "ft": ("contact", ft)},
        coords={"axis": ["x", "y"]}, attrs={"pstar": PSTAR, "time": 0.1})


@pytest.fixture(scope="module")
def sets():
    rng = np.random.default_rng(7)
    friction = []
    for mu, (P, e) in {0.1: (6.0, 2.2), 0.5: (10.0, 2.0), 1.0: (12.0, 1.8)}.items():
        friction += ellipse_set(P, e, mu=mu, noise=0.2, seeds=(0, 1), rng=rng)
    damping = []
    for kv, (P, e) in {25.0: (8.0, 2.1), 100.0: (10.0, 2.0), 2000.0: (14.0, 1.6)}.items():
        damping += ellipse_set(P, e, kv=kv, noise=0.2, seeds=(0,), rng=rng, set_name="damping",
                               n_intervals=15, interval=0.002)
    divergence = []
    for r in (-1.5, -2.0, -3.8, -5.0):
        for o in ("x", "y"):
            divergence.append(make_experiment(
                0, 0, ratio=r, orientation=o, seed=0, kv=2000.0, set_name="divergence",
                n_intervals=15, interval=0.002,
                drift=lambda t, r=r: ((9 + 1.2 * r) * PSTAR * (1 - 10 * t),
                                      (1 + 0.8 * r) * PSTAR * (1 - 10 * t))))
    doubled = ellipse_set(10.5, 2.0, noise=0.2, seeds=(0, 1, 2), rng=rng, set_name="size_check",
                          size="doubled", ratios=(1.0, 0.0, -1.0))
    normal = ellipse_set(10.0, 2.0, noise=0.3, seeds=(0, 1, 2), rng=rng, ratios=(1.0, 0.0, -1.0))
    return {
        "friction": an.assemble(friction, "friction", "mu"),
        "damping": an.assemble(damping, "damping", "kv"),
        "divergence": an.assemble(divergence + damping, "divergence", "time",
                                  times=[0.01, 0.02, 0.03]),
        "size_check": an.assemble(normal + doubled, "size_check", "size"),
        "experiments": friction[:1] + damping[-2:],
    }


def test_fig1(tmp_path):
    check_figure(plots.fig1(snapshot(), tmp_path / "figures" / "fig1.png"), "fig1")


def test_fig1_without_contacts(tmp_path):
    s = snapshot(n=40).isel(contact=slice(0, 0))
    check_figure(plots.fig1(s, tmp_path / "fig1.png"), "fig1")


def test_fig2(sets, tmp_path):
    check_figure(plots.fig2(sets["friction"], tmp_path / "fig2.png", n_boot=5), "fig2")


def test_fig3(sets, tmp_path):
    check_figure(plots.fig3(sets["damping"], tmp_path / "fig3.png", n_boot=5), "fig3")


def test_fig4(sets, tmp_path):
    check_figure(plots.fig4(sets["divergence"], tmp_path / "fig4.png"), "fig4")


def test_normality(sets, tmp_path):
    curves = [sets[k] for k in ("friction", "damping", "divergence")]
    check_figure(plots.fig_normality(curves, tmp_path / "normality.png"), "normality")


def test_failing_fraction(sets, tmp_path):
    paths = plots.fig_failing_fraction([sets["friction"], sets["damping"]], sets["experiments"],
                                       tmp_path / "failing_fraction.png")
    check_figure(paths, "failing_fraction")


def test_size_check(sets, tmp_path):
    check_figure(plots.fig_size_check(sets["size_check"], tmp_path / "size_check.png"),
                 "size_check")


def test_figures_from_stored_files(sets, tmp_path):
    """The figures work from yield-curve files read back, as the workflow uses them."""
    path = tmp_path / "divergence.nc"
    sets["divergence"].to_netcdf(path)
    yc = an.load_yield_curve(path)
    check_figure(plots.fig4(yc, tmp_path / "fig4.png"), "fig4")


def test_figure_path_must_be_png(sets, tmp_path):
    with pytest.raises(ValueError, match="png"):
        plots.fig4(sets["divergence"], tmp_path / "fig4.svg")


# --- the figure table ------------------------------------------------------------------------

def test_every_figure_of_the_table_is_drawn_by_an_exported_function():
    for name, f in FIGURES.items():
        assert f.name == name and f.path == f"results/figures/{name}.png"
        fn = plots.plot_function(f)
        assert getattr(plots, fn.__name__) is fn, name
        assert f.caption.endswith(".") and "\n" not in f.caption, name
        assert f.size is None or plots.FIGSIZE[name] == f.size


def test_the_programme_figures_are_the_rules_figures():
    assert made_by("fig1", "yield_curve_figure") == (
        "fig1", "fig2", "fig3", "fig4", "normality", "failing_fraction", "size_check")
    assert all(FIGURES[n].pdf and FIGURES[n].sets for n in made_by("yield_curve_figure"))
    assert not FIGURES["fig1"].sets


@pytest.mark.parametrize("name", made_by("fig1", "yield_curve_figure"))
def test_the_table_draws_each_programme_figure(sets, tmp_path, name):
    """As workflow/scripts/figure.py does: loaded sets, the snapshot and the series in."""
    f = FIGURES[name]
    paths = plots.draw(f, tmp_path / f"{name}.png", curves={s: sets[s] for s in f.sets},
                       snapshot=snapshot() if not f.sets else None,
                       series=sets["experiments"] if f.series else ())
    check_figure(paths, name)


def test_save_writes_the_png_alone_unless_asked_for_the_pdf(tmp_path):
    fig = plots.new_figure("flag_quality")
    fig.add_subplot().plot([0, 1], [1, 0])
    assert plots.save(fig, tmp_path / "a.png") == (tmp_path / "a.png",)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]
    with Image.open(tmp_path / "a.png") as im:
        assert im.size == plots.pixel_size("flag_quality") and "Software" not in im.info


def test_flag_quality_figure_is_drawn(tmp_path):
    from PIL import Image

    from floedem.plots.convergence import plot_flag_quality
    from floedem.studies import flag_quality as fq

    table = fq.flag_quality(synthetic_study())
    png = plot_flag_quality(table, tmp_path / "flag_quality.png")
    with Image.open(png) as im:
        assert im.size == (3000, 1600)  # 15 x 8 in at 200 dpi
    assert not list(tmp_path.glob(".*.part"))  # written atomically
