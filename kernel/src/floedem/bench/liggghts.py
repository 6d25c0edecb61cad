"""LIGGGHTS as a second code for floedem's cases: the data file, the input script, the run and
its log (Debian package ``liggghts``, a LAMMPS-derived granular code). The comparison that
uses it is :mod:`floedem.bench.vs_liggghts`.

How a floedem case becomes a LIGGGHTS one (:func:`write_data`, :func:`input_script`):

- ``dimension 2``, ``atom_style sphere``, periodic x, y (and z, as 2-D needs), ``fix
  enforce2d``; the same positions, diameters and density: in 2-D, LIGGGHTS 3.8 reads the
  data file's density as an areal one (mass rho pi r^2, as floedem's; the run checks the
  total) and ``fix nve/sphere`` uses the disk's moment of inertia m r^2 / 2, as floedem does;
- its closest contact model: ``pair_style gran model hooke/stiffness tangential history`` with
  ``absolute_damping on``, ``limitForce on`` (no tension) and ``tangential_damping off``: a
  linear spring kn and dashpot cn in the normal direction and a tangential spring kt = ks
  capped at mu |Fn| (Coulomb), its history dropped when a contact opens, as in eqs. (6-7).
  floedem's experiments use the viscous-plastic normal force of eqs. (4-5), which LIGGGHTS
  does not have (:class:`Contacts` holds the law it runs);
- ``fix deform`` with the true strain rates (``trate``, the sign flipped to LIGGGHTS's
  extension-positive convention) and ``remap v``: the disks start on the affine velocity
  field of the deforming space and periodic images differ by the box rate, so the relative
  velocity at a contact includes eps_s . (x2 - x1) as in eq. (3);
- ``fix nve/sphere``: velocity Verlet, where floedem uses the leapfrog of eqs. (1-2) (one
  force evaluation a step in both);
- a neighbour skin equal to floedem's margin, ``neigh_modify delay 0 every 1 check yes``
  (rebuild once a disk has moved half a skin, floedem's refresh rule too, though LIGGGHTS
  counts the affine motion and the box change where floedem counts the peculiar motion and
  the growth of space), thermo output only ``THERMO_SAMPLES + 1`` times a run (each samples
  the contact count and the total mass).

A data file cannot carry LIGGGHTS's tangential contact history, so LIGGGHTS starts with none.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import statistics
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..core import State

logger = logging.getLogger(__name__)

THERMO_SAMPLES = 10
EXECUTABLE = "liggghts"
INSTALL_HINT = ("LIGGGHTS is not on PATH: install the Debian package with "
                "`apt-get install liggghts` (it provides /usr/bin/liggghts)")
PAIR_STYLE = ("gran model hooke/stiffness tangential history absolute_damping on limitForce on "
              "tangential_damping off")


@dataclass(frozen=True)
class Contacts:
    """The LIGGGHTS contact law, in floedem's units (N/m, N s/m) and the neighbour skin (m)."""

    kn: float
    kt: float
    cn: float
    mu: float
    skin: float


def executable() -> str:
    """The LIGGGHTS executable on PATH (else a RuntimeError saying how to install it)."""
    path = shutil.which(EXECUTABLE)
    if path is None:
        raise RuntimeError(INSTALL_HINT)
    return path


def version(exe: str) -> str:
    """The banner's version, e.g. 'LIGGGHTS-PUBLIC 3.8.0'."""
    out = subprocess.run([exe, "-log", "none", "-h"], stdin=subprocess.DEVNULL, capture_output=True,
                         text=True, timeout=60).stdout
    m = re.search(r"LIGGGHTS \(Version ([^,)]+)", out)
    if m is None:
        return out.splitlines()[0] if out else "unknown"
    return m.group(1).strip()


def areal_density(state: State) -> np.ndarray:
    """Per-disk density with pi r^2 rho equal to floedem's mass (kg/m^2): LIGGGHTS 3.8 gives a
    sphere of a 2-D run the disk's mass (checked: ``mass_relative_error`` of every run). Its
    ``write_data`` writes the density back as m / (4/3 pi r^3), so the final data file's
    density column is not this one."""
    return state.mass / (np.pi * state.radius**2)


def wrapped(state: State) -> np.ndarray:
    """Positions inside the cell (floedem wraps them at neighbour refreshes only)."""
    return np.mod(state.x, state.cell)


def affine_velocity(state: State, strain_rate: Sequence[float]) -> np.ndarray:
    """The velocity of the deforming space (convergence positive) at the wrapped positions,
    about the cell centre, which LIGGGHTS's ``fix deform`` keeps fixed."""
    rate = -np.asarray(strain_rate, dtype=float)
    return rate * (wrapped(state) - 0.5 * state.cell)


def _num(value) -> str:
    """A float as the shortest text that reads back to the same bits."""
    return repr(float(value))


def box_z(state: State) -> float:
    """Half the box height along z: one largest diameter (2-D runs make no z images)."""
    return 2.0 * float(np.max(state.radius))


def write_data(path, state: State, velocity: Optional[np.ndarray] = None) -> None:
    """The sample as a LIGGGHTS ``atom_style sphere`` data file: box [0, Lx) x [0, Ly), disks
    at z = 0 with their diameters and ``areal_density``; velocities (peculiar plus
    ``velocity``, if given) and spins about z."""
    x = wrapped(state)
    v = state.v + (0.0 if velocity is None else velocity)
    rho = areal_density(state)
    hz = box_z(state)
    lines = [
        f"floedem sample, {state.n} disks (floedem.bench.vs_liggghts)",
        "",
        f"{state.n} atoms",
        "1 atom types",
        "",
        f"0 {_num(state.cell[0])} xlo xhi",
        f"0 {_num(state.cell[1])} ylo yhi",
        f"{_num(-hz)} {_num(hz)} zlo zhi",
        "",
        "Atoms",
        "",
    ]
    lines += [f"{i + 1} 1 {_num(2.0 * state.radius[i])} {_num(rho[i])} {_num(x[i, 0])} "
              f"{_num(x[i, 1])} 0" for i in range(state.n)]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {_num(v[i, 0])} {_num(v[i, 1])} 0 0 0 {_num(state.omega[i])}"
              for i in range(state.n)]
    Path(path).write_text("\n".join(lines) + "\n")


def input_script(data_file: str, law: Contacts, dt: float, steps: int,
                 strain_rate: Sequence[float], final_data: str,
                 thermo_samples: int = THERMO_SAMPLES) -> str:
    """The LIGGGHTS input: the benchmark case of the module docstring."""
    ex, ey = (-float(r) for r in strain_rate)  # LIGGGHTS: extension positive
    every = max(1, steps // thermo_samples)
    return f"""\
# floedem.bench.vs_liggghts: the floedem benchmark case in LIGGGHTS
units           si
dimension       2
atom_style      sphere
atom_modify     map array
boundary        p p p
newton          off
communicate     single vel yes
processors      1 1 1
read_data       {data_file}

neighbor        {_num(law.skin)} bin
neigh_modify    delay 0 every 1 check yes

pair_style      {PAIR_STYLE}
pair_coeff      * *
fix             kn all property/global kn peratomtypepair 1 {_num(law.kn)}
fix             kt all property/global kt peratomtypepair 1 {_num(law.kt)}
fix             gn all property/global gamman_abs peratomtypepair 1 {_num(law.cn)}
fix             gt all property/global gammat_abs peratomtypepair 1 0
fix             mu all property/global coefficientFriction peratomtypepair 1 {_num(law.mu)}

timestep        {_num(dt)}
fix             integrate all nve/sphere
fix             plane all enforce2d
fix             deform all deform 1 x trate {_num(ex)} y trate {_num(ey)} remap v

compute         touching all contact/atom
compute         contacts2 all reduce sum c_touching
variable        mass equal mass(all)
thermo_style    custom step atoms c_contacts2 v_mass ke
thermo          {every}
thermo_modify   norm no
run             {steps}
write_data      {final_data}
"""


THERMO = ("step", "atoms", "contacts2", "mass", "kinetic_energy")  # thermo_style, in order
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs(?: \(\d+ MPI x \d+ OpenMP\))? "
                  r"for (\d+) steps with (\d+) atoms")


def parse_log(text: str) -> dict:
    """The numbers of one LIGGGHTS run from its log: loop time (s), procs, steps, atoms,
    neighbour-list builds, dangerous builds, and the thermo table (columns ``THERMO``, as
    ``input_script`` writes them: contacts2 is twice the number of contacts)."""
    m = LOOP.search(text)
    if m is None:
        raise ValueError("no 'Loop time of ... on ... procs for ... steps with ... atoms' line "
                         "in the LIGGGHTS log: the run did not finish")
    out = dict(loop_time_s=float(m.group(1)), procs=int(m.group(2)), steps=int(m.group(3)),
               atoms=int(m.group(4)))
    for key, label in (("neighbour_builds", "Neighbor list builds"),
                       ("dangerous_builds", "Dangerous builds")):
        b = re.search(rf"{label} = (\d+)", text)
        out[key] = int(b.group(1)) if b else None
    rows, width = [], None
    for line in text[:m.start()].splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            width, rows = len(words), []
        elif width and len(words) == width and _numbers(words):
            rows.append([float(w) for w in words])
    if len(rows) == 0 or width != len(THERMO):
        raise ValueError(f"no thermo table with the columns {THERMO} before the 'Loop time' line")
    out["thermo"] = dict(zip(THERMO, np.array(rows).T.tolist()))
    out["breakdown"] = {name.lower(): float(s) for name, s in
                        re.findall(r"^(Pair|Neigh|Comm|Outpt|Other) +time \(%\) = ([0-9.eE+-]+)",
                                   text, re.M)}
    return out


def _numbers(words) -> bool:
    try:
        [float(w) for w in words]
    except ValueError:
        return False
    return True


def read_final(path) -> dict:
    """Box (lo, hi along x, y, z), positions (N, 3) and velocities (N, 3), in atom-ID order,
    from a LIGGGHTS ``write_data`` file of ``atom_style sphere``."""
    section, xs, vs, lo, hi = None, {}, {}, [0.0] * 3, [0.0] * 3
    for line in Path(path).read_text().splitlines():
        words = line.split("#")[0].split()
        if len(words) == 4 and words[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            k = "xyz".index(words[2][0])
            lo[k], hi[k] = float(words[0]), float(words[1])
        elif len(words) == 1 and words[0].isalpha():
            section = words[0]
        elif section == "Atoms" and len(words) >= 7:  # id type diameter density x y z ...
            xs[int(words[0])] = [float(w) for w in words[4:7]]
        elif section == "Velocities" and len(words) >= 4:  # id vx vy vz wx wy wz
            vs[int(words[0])] = [float(w) for w in words[1:4]]
    ids = sorted(xs)
    return dict(lo=np.array(lo), hi=np.array(hi), x=np.array([xs[i] for i in ids]),
                v=np.array([vs[i] for i in ids]))


def peculiar_kinetic_energy(mass, x, v, lo, hi, strain_rate) -> float:
    """Translational kinetic energy relative to the deforming space about the box centre (J)."""
    centre = 0.5 * (np.asarray(lo)[:2] + np.asarray(hi)[:2])
    u = v[:, :2] + np.asarray(strain_rate) * (x[:, :2] - centre)
    return float(0.5 * np.sum(mass[:, None] * u**2))


def run_liggghts(state: State, law: Contacts, dt: float, steps: int, workdir, exe: str,
                 repeats: int = 1, *, strain_rate: Sequence[float]) -> dict:
    """Write the case (``strain_rate``: floedem's, convergence positive) to ``workdir`` and run
    it ``repeats`` times on one thread; returns the numbers of the fastest run (timing and its
    breakdown, contacts, neighbour builds), the checks (total mass against floedem's, largest
    z position or speed, which 2-D keeps at 0) and the paths of the input script and log."""
    work = Path(workdir)
    work.mkdir(parents=True, exist_ok=True)
    tag = f"N{state.n}"
    data, script = work / f"{tag}.data", work / f"{tag}.in"
    final = work / f"{tag}.final.data"
    write_data(data, state, affine_velocity(state, strain_rate))
    script.write_text(input_script(data.name, law, dt, steps, strain_rate, final.name))
    env = dict(os.environ, OMP_NUM_THREADS="1")
    runs = []
    for k in range(repeats):
        logfile = work / f"{tag}.log" if k == 0 else work / f"{tag}.repeat.log"
        # an error in one rank (a bad data file) aborts without a message in the log
        proc = subprocess.run([exe, "-in", script.name, "-log", logfile.name, "-nocite"],
                              cwd=work, env=env, stdin=subprocess.DEVNULL,
                              capture_output=True, text=True)
        text = logfile.read_text() if logfile.exists() else ""
        if proc.returncode != 0 or "ERROR" in text:
            err = [l for l in (text + proc.stdout).splitlines() if "ERROR" in l]
            raise RuntimeError(f"LIGGGHTS failed (exit {proc.returncode}) on {script}: "
                               f"{'; '.join(err) or (proc.stdout + proc.stderr)[-2000:]}")
        runs.append(parse_log(text))
    (work / f"{tag}.repeat.log").unlink(missing_ok=True)
    for r in runs:
        if (r["steps"], r["atoms"], r["procs"]) != (steps, state.n, 1):
            raise RuntimeError(f"LIGGGHTS ran {r['steps']} steps with {r['atoms']} atoms on "
                               f"{r['procs']} procs, expected {steps}, {state.n}, 1")
    best = min(runs, key=lambda r: r["loop_time_s"])
    median = statistics.median(r["loop_time_s"] for r in runs)
    contacts2 = np.asarray(best["thermo"]["contacts2"])
    end = read_final(final)
    row = dict(
        steps=steps, repeats=repeats, dt=dt, wall_s=best["loop_time_s"], wall_s_median=median,
        particle_steps_per_s=state.n * steps / best["loop_time_s"],
        particle_steps_per_s_median=state.n * steps / median,
        time_breakdown_s=best["breakdown"],
        contacts_per_disk=float(np.mean(contacts2)) / state.n,
        contacts_per_disk_start=float(contacts2[0]) / state.n,
        contacts_per_disk_end=float(contacts2[-1]) / state.n,
        contact_samples=len(contacts2),
        neighbour_builds=best["neighbour_builds"], dangerous_builds=best["dangerous_builds"],
        kinetic_energy_end=peculiar_kinetic_energy(state.mass, end["x"], end["v"], end["lo"],
                                                   end["hi"], strain_rate),
        cell_end=(end["hi"] - end["lo"])[:2].tolist(),
        mass_relative_error=float(best["thermo"]["mass"][0] / np.sum(state.mass) - 1.0),
        out_of_plane=float(max(np.max(np.abs(end["x"][:, 2])), np.max(np.abs(end["v"][:, 2])))),
        input_script=str(script), log=str(work / f"{tag}.log"),
    )
    logger.info(f"N = {state.n}: LIGGGHTS {steps} steps x {repeats}, best {row['wall_s']:.3f} s, "
                f"median {median:.3f} s: {row['particle_steps_per_s']:.3e} particle-steps/s, "
                f"{row['contacts_per_disk']:.3f} contacts per disk, {row['neighbour_builds']} "
                f"neighbour builds")
    return row
