"""floedem.bench.liggghts (the adapter) and floedem.bench.vs_liggghts (the comparison): the LIGGGHTS
data file and input script, the log and data-file readers on canned text, and (where
``liggghts`` is installed) a tiny real run of the case."""

import shutil

import numpy as np
import pytest

from floedem.bench import kernel as bench, vs_liggghts as bench_liggghts, liggghts as lg
from floedem.runs import samples
from floedem.core import State

LAW = lg.Contacts(kn=2.5e5, kt=2.5e5, cn=9.5, mu=0.5, skin=0.005)

# trimmed from a real LIGGGHTS 3.8.0 log of the N = 4000 case
LOG = """\
LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26-19:42:32 by buildd, git commit unknown)
run             4000
Setting up run at Sat Dec 12 21:39:29 2026

Memory usage per processor = 7.40814 Mbytes
    Step    Atoms       contacts           mass         KinEng 
       0     4000          15872      7.8712541   0.0015077658 
    2000     4000          16038      7.8712541     0.12358128 
    4000     4000          16050      7.8712541    0.048988308 
Loop time of 2.88199 on 1 procs for 4000 steps with 4000 atoms, finish time Sat Dec 12 21:39:32 2026


Pair  time (%) = 2.49035 (86.4109)
Neigh time (%) = 0.0224854 (0.780206)
Comm  time (%) = 0.0226727 (0.786703)
Outpt time (%) = 0.00212016 (0.0735661)
Other time (%) = 0.344357 (11.9486)

Total # of neighbors = 9490
Ave neighs/atom = 2.3725
Neighbor list builds = 19
Dangerous builds = 0
write_data      N4000.final.data
"""

FINAL = """\
LAMMPS data file via write_data, version Version LIGGGHTS-PUBLIC 3.8.0, timestep = 4000

2 atoms
1 atom types

1.0e-03 3.0e+00 xlo xhi
-5.0e-04 2.0e+00 ylo yhi
-6.0e-02 6.0e-02 zlo zhi

Atoms

2 1 5.0e-02 2.8e+01 2.0e-01 1.0e-01 0.0e+00 0 0 0
1 1 4.0e-02 3.0e+01 1.0e-01 3.0e-01 0.0e+00 0 0 0

Velocities

1 1.0e-03 2.0e-03 0.0e+00 0.0e+00 0.0e+00 5.0e-01
2 -1.0e-03 0.0e+00 0.0e+00 0.0e+00 0.0e+00 0.0e+00
"""


def three_disks() -> State:
    x = [[0.1, 0.2], [0.35, 0.2], [0.62, 0.71]]  # the last one has left the cell along x
    s = State.from_disks(x, [0.02, 0.025, 0.03], [0.6, 0.8], rho=1.0)
    s.v = np.array([[0.01, 0.0], [0.0, -0.02], [0.0, 0.0]])
    s.omega = np.array([0.0, 1.5, 0.0])
    return s


def sections(text: str) -> dict:
    out, name = {"header": []}, "header"
    for line in text.splitlines():
        if line in ("Atoms", "Velocities"):
            name = line
            out[name] = []
        elif line.strip():
            out[name].append(line.split())
    return out


def test_data_file_has_floedems_disks_in_the_plane(tmp_path):
    s = three_disks()
    rate = (0.02, -0.01)
    lg.write_data(tmp_path / "d.data", s, lg.affine_velocity(s, rate))
    sec = sections((tmp_path / "d.data").read_text())
    header = [" ".join(w) for w in sec["header"]]
    assert "3 atoms" in header and "1 atom types" in header
    assert "0 0.6 xlo xhi" in header and "0 0.8 ylo yhi" in header
    zlo, zhi = (float(w) for w in sec["header"][-1][:2])
    assert zlo == -zhi and zhi >= 2 * s.radius.max()
    atoms = np.array(sec["Atoms"], dtype=float)
    np.testing.assert_array_equal(atoms[:, 0], [1, 2, 3])
    np.testing.assert_array_equal(atoms[:, 2], 2 * s.radius)
    # LIGGGHTS in 2-D: mass = pi r^2 density, floedem's disk mass
    np.testing.assert_allclose(np.pi * s.radius**2 * atoms[:, 3], s.mass, rtol=1e-15)
    np.testing.assert_allclose(atoms[:, 4:6], [[0.1, 0.2], [0.35, 0.2], [0.02, 0.71]],
                               rtol=1e-12)
    assert np.all(atoms[:, 6] == 0)
    vel = np.array(sec["Velocities"], dtype=float)
    affine = np.array([[-0.02 * (0.1 - 0.3), 0.01 * (0.2 - 0.4)],
                       [-0.02 * (0.35 - 0.3), 0.01 * (0.2 - 0.4)],
                       [-0.02 * (0.02 - 0.3), 0.01 * (0.71 - 0.4)]])  # the third wrapped
    np.testing.assert_allclose(vel[:, 1:3], s.v + affine, rtol=1e-12)
    assert np.all(vel[:, 3:6] == 0)
    np.testing.assert_array_equal(vel[:, 6], s.omega)


def test_input_script_states_the_case():
    text = lg.input_script("d.data", LAW, 9.7e-06, 4000, (0.02, -0.01), "end.data")
    lines = {" ".join(line.split()) for line in text.splitlines()}
    for line in ("dimension 2", "atom_style sphere", "boundary p p p", "read_data d.data",
                 "neighbor 0.005 bin", "neigh_modify delay 0 every 1 check yes",
                 f"pair_style {lg.PAIR_STYLE}", "timestep 9.7e-06", "fix plane all enforce2d",
                 "fix integrate all nve/sphere", "thermo 400", "run 4000",
                 "fix deform all deform 1 x trate -0.02 y trate 0.01 remap v",
                 "fix kn all property/global kn peratomtypepair 1 250000.0",
                 "fix kt all property/global kt peratomtypepair 1 250000.0",
                 "fix gn all property/global gamman_abs peratomtypepair 1 9.5",
                 "fix mu all property/global coefficientFriction peratomtypepair 1 0.5",
                 "write_data end.data"):
        assert line in lines, line
    assert "tangential history" in lg.PAIR_STYLE and "hooke/stiffness" in lg.PAIR_STYLE


def test_parse_log_reads_the_loop_time_builds_and_contacts():
    r = lg.parse_log(LOG)
    assert r["loop_time_s"] == 2.88199
    assert (r["procs"], r["steps"], r["atoms"]) == (1, 4000, 4000)
    assert (r["neighbour_builds"], r["dangerous_builds"]) == (19, 0)
    assert r["thermo"]["step"] == [0, 2000, 4000]
    assert r["thermo"]["contacts2"] == [15872, 16038, 16050]
    assert r["thermo"]["mass"][0] == 7.8712541
    assert r["breakdown"]["pair"] == 2.49035 and r["breakdown"]["neigh"] == 0.0224854


def test_parse_log_reads_the_openmp_form_and_fails_on_an_unfinished_run():
    line = "Loop time of 1.5 on 2 procs (2 MPI x 1 OpenMP) for 10 steps with 7 atoms"
    text = LOG.split("Loop time")[0] + line + "\n"
    r = lg.parse_log(text)
    assert (r["loop_time_s"], r["procs"], r["steps"], r["atoms"]) == (1.5, 2, 10, 7)
    assert r["neighbour_builds"] is None
    with pytest.raises(ValueError, match="Loop time"):
        lg.parse_log(LOG.split("Loop time")[0])


def test_read_final_orders_by_atom_id(tmp_path):
    (tmp_path / "f.data").write_text(FINAL)
    end = lg.read_final(tmp_path / "f.data")
    np.testing.assert_array_equal(end["lo"], [1e-3, -5e-4, -0.06])
    np.testing.assert_array_equal(end["hi"], [3.0, 2.0, 0.06])
    np.testing.assert_array_equal(end["x"], [[0.1, 0.3, 0.0], [0.2, 0.1, 0.0]])
    np.testing.assert_array_equal(end["v"], [[1e-3, 2e-3, 0.0], [-1e-3, 0.0, 0.0]])


def test_a_missing_liggghts_says_how_to_install_it(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match="apt-get install liggghts"):
        lg.executable()
    with pytest.raises(RuntimeError, match="apt-get install liggghts"):
        bench_liggghts.run(sizes=(100,), steps=4)


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS is not installed")
def test_tiny_run_is_the_same_case_in_both_codes(tmp_path):
    state = bench.make_sample(100)
    law = bench_liggghts.contact_law(state, samples.Preparation(n_disks=100))
    steps = 200
    dt = bench.bench_phase(state, steps).interval / (steps // 4)
    theirs = lg.run_liggghts(state, law, dt, steps, tmp_path, lg.executable(), repeats=1,
                             strain_rate=bench.STRAIN_RATE)
    ours = bench_liggghts.time_same_law(state, law, dt, steps, 1)
    assert theirs["steps"] == steps and theirs["dt"] == dt
    assert abs(theirs["mass_relative_error"]) < 1e-6  # LIGGGHTS's masses are floedem's
    assert theirs["out_of_plane"] == 0.0
    coordination = samples.contact_summary(state)["coordination"]
    assert theirs["contacts_per_disk_start"] == pytest.approx(coordination, rel=1e-9)
    assert theirs["contacts_per_disk"] == pytest.approx(ours["contacts_per_disk"], rel=0.05)
    # the same true strain rates: the same cell at the end
    np.testing.assert_allclose(theirs["cell_end"], ours["cell_end"], rtol=1e-9)
    assert (tmp_path / "N100.in").exists() and (tmp_path / "N100.log").exists()
    assert lg.version(lg.executable()).startswith("LIGGGHTS")
