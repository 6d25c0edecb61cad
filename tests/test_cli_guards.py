"""The command line refuses what it cannot do before any work, in one line and not a
traceback: an output over its input, a bad number, a damaged or incomplete sample, Ctrl-C,
out of memory; and --set reads numbers as numbers."""

import os
import subprocess
import sys

import pytest

from damaged_files import flip, rewrite
from floedem.data import io


# --- an output that resolves to an input is refused before any work ------------------------

def _run_cli(capsys, *argv):
    from floedem import cli

    rc = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _alias(kind, target, folder):
    """Another path of the file ``target``: the same name, a detour, a symlink, a hard link."""
    if kind == "same":
        return target
    if kind == "detour":
        (folder / "sub").mkdir(exist_ok=True)
        return folder / "sub" / ".." / target.name
    link = folder / f"{kind}.nc"
    (os.symlink if kind == "symlink" else os.link)(target, link)
    return link


ALIASES = ("same", "detour", "symlink", "hardlink")


@pytest.mark.parametrize("alias", ALIASES)
def test_experiment_output_over_its_sample_is_refused(tmp_path, small_stages, capsys, alias):
    sample = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    before = sample.read_bytes()
    rc, out, err = _run_cli(capsys, "experiment", "--sample", sample, "--output",
                            _alias(alias, sample, tmp_path), "--duration", "0.002",
                            "--interval", "0.002")
    assert rc != 0 and "--output" in err and "--sample" in err
    assert len(err.strip().splitlines()) == 1 and "interval 1" not in out  # before any work
    assert sample.read_bytes() == before


@pytest.mark.parametrize("alias", ALIASES)
@pytest.mark.parametrize("option", ["--input", "--config"])
def test_prepare_output_over_an_input_is_refused(tmp_path, small_stages, capsys, alias, option):
    sample = io.write_sample(small_stages["fill"], tmp_path / "fill.nc")
    config = tmp_path / "c.yaml"
    config.write_text("preparation: {n_disks: 100}\n")
    target = sample if option == "--input" else config
    before = target.read_bytes()
    rc, out, err = _run_cli(capsys, "prepare", "compact", "--mu", "0.5", "--seed", "1",
                            "--input", sample, "--config", config,
                            "--output", _alias(alias, target, tmp_path))
    assert rc != 0 and "--output" in err and option in err
    assert len(err.strip().splitlines()) == 1 and out == ""
    assert target.read_bytes() == before


@pytest.mark.parametrize("option, value", [("--mu", "nan"), ("--mu", "-1"), ("--mu", "inf"),
                                           ("--seed", "-1")])
def test_prepare_refuses_a_bad_number_naming_it(tmp_path, capsys, option, value):
    args = {"--mu": "0.5", "--seed": "1", option: value}
    rc, out, err = _run_cli(capsys, "prepare", "fill", *[x for kv in args.items() for x in kv],
                            "--set", "n_disks=20", "--output", tmp_path / "fill.nc")
    assert rc != 0 and option in err and value in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "fill.nc").exists()


def test_the_cli_names_a_damaged_sample_in_one_line(tmp_path, small_stages, capsys):
    path = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    data = path.read_bytes()
    x = small_stages["relax"].state.x.tobytes()
    path.write_bytes(flip(data, data.find(x) + len(x) // 2, "xor 5a"))
    rc, out, err = _run_cli(capsys, "experiment", "--sample", path, "--output", tmp_path / "o.nc")
    assert rc == 1 and str(path) in err and "damaged" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.nc").exists()


# --- one line where a traceback used to be --------------------------------------------------

MISSING = {
    "no mass": dict(name="mass", drop=True),
    "no v": dict(name="v", drop=True),
    "no omega": dict(name="omega", drop=True),
    "no seed": dict(name=None, attrs={"seed": None}),
    "no mu": dict(name=None, attrs={"mu": None}),
    "no n_disks": dict(name=None, attrs={"n_disks": None}),
    "no stage": dict(name=None, attrs={"stage": None}),
}


@pytest.mark.parametrize("case", MISSING)
def test_a_sample_missing_a_field_is_one_line_naming_it(tmp_path, small_stages, capsys, case):
    change = MISSING[case]
    path = rewrite(io.write_sample(small_stages["relax"], tmp_path / "s.nc"), **change)
    rc, out, err = _run_cli(capsys, "experiment", "--sample", path, "--output", tmp_path / "o.nc")
    field = case.split()[1]
    assert rc == 1 and str(path) in err and f"'{field}'" in err, err
    assert len(err.strip().splitlines()) == 1


def _signal_state(pid: int) -> str:
    """A live process's signal masks and each thread's state and kernel wait channel."""
    from pathlib import Path

    proc = Path(f"/proc/{pid}")
    try:
        lines = [l for l in (proc / "status").read_text().splitlines() if l.startswith("Sig")]
        for task in sorted((proc / "task").iterdir()):
            stat = (task / "stat").read_text().split()
            wchan = (task / "wchan").read_text() if (task / "wchan").exists() else ""
            lines.append(f"thread {task.name}: state {stat[2]}, wchan {wchan}")
    except OSError as e:
        lines = [f"unreadable: {e}"]
    return "; ".join(lines)


def test_ctrl_c_exits_130_with_one_line(tmp_path, small_stages):
    import signal
    import time

    sample = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    out = tmp_path / "run.nc"
    # SIGINT at its default in the child, as in a terminal: a suite run as a background job
    # of a shell without job control (`make test &`, nohup, a CI step) inherits SIGINT
    # ignored (SigIgn 0x7), and Python keeps an ignored SIGINT ignored, so no Ctrl-C could
    # reach the run: the cause of this test's old failures
    p = subprocess.Popen([sys.executable, "-m", "floedem", "experiment", "--sample", str(sample),
                          "--output", str(out), "--duration", "100", "--interval", "0.0005"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert "interval 1:" in p.stdout.readline()  # the kernel is running
        t0 = time.monotonic()
        # Ctrl-C, again every 5 s until it ends (a second Ctrl-C is what a user does)
        sent, err = 0, ""
        for _ in range(6):
            p.send_signal(signal.SIGINT)
            sent += 1
            try:
                _, err = p.communicate(timeout=5)
                break
            except subprocess.TimeoutExpired:
                continue
        # where a run ignores the signals: its signal masks and its threads' states, read
        # before it is killed (SigBlk / SigIgn bit 2 is SIGINT)
        state = "" if p.poll() is not None else _signal_state(p.pid)
    finally:
        p.kill()
    elapsed = time.monotonic() - t0
    # (a failure says what happened: the exit status, the signals sent, and what it wrote)
    assert p.returncode == 130 and elapsed < 30, (p.returncode, elapsed, sent, state, err[-2000:])
    assert err.strip().splitlines() == ["floedem experiment: interrupted"], err
    assert not out.exists() and [f.name for f in tmp_path.iterdir()] == ["s.nc"]


def test_the_cli_reports_out_of_memory_in_one_line(tmp_path, small_stages, capsys, monkeypatch):
    from floedem import _kernel

    def bad_alloc(*args):
        raise MemoryError("std::bad_alloc")

    monkeypatch.setattr(_kernel, "run_phase", bad_alloc)
    sample = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    rc, out, err = _run_cli(capsys, "experiment", "--sample", sample, "--output", tmp_path / "o.nc")
    assert rc == 1 and f"N = {small_stages['relax'].state.n}" in err and "out of memory" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("setting, key, value", [
    ("safety_factor=1e6", "safety_factor", 1e6),
    ("kn=2.5E+5", "kn", 2.5e5),
    ("fill_speed=2e-2", "fill_speed", 0.02),
    ("n_disks=2e1", "n_disks", 20),
    ("n_disks=30", "n_disks", 30),
    ("compaction_mu=null", "compaction_mu", None),
    ("compaction_mu=1e-1", "compaction_mu", 0.1),
])
def test_set_reads_numbers_as_numbers(setting, key, value):
    from floedem import cli

    k, parsed = cli.parse_setting(setting)
    assert k == key and parsed == value and type(parsed) is type(value)


@pytest.mark.parametrize("setting", ["n_disks=2.5", "fill_speed=fast", "kn=", "nonsense=1",
                                     "kn"])
def test_set_refuses_what_is_not_a_value_of_the_parameter(setting):
    from floedem import cli

    with pytest.raises(ValueError, match="--set"):
        cli.parse_setting(setting)


def test_set_with_an_exponent_reaches_the_sample(tmp_path, capsys):
    rc, out, err = _run_cli(capsys, "prepare", "fill", "--mu", "0.5", "--seed", "1", "--set",
                            "n_disks=2e1", "--set", "fill_speed=2e-2", "--output",
                            tmp_path / "fill.nc")
    assert rc == 0, err
    sample = io.read_sample(tmp_path / "fill.nc")
    assert sample.state.n == 20 and sample.attrs["prep_fill_speed"] == 0.02


# --- the command line as strict as the workflow ---------------------------------------------

CONFIGS = {
    "misspelled section": ("preparaton:\n  n_disks: 20\n", "'preparaton' was unexpected"),
    "bad value": ("preparation: {n_disks: 20, kn: -1}\n", "preparation.kn"),
    "empty": ("", "empty"),
    "a list": ("- 1\n- 2\n", "a list"),
    "broken": ("preparation: {n_disks: [\n", "line 2"),
    "python tag": ("preparation: !!python/object/apply:os.system [echo]\n", "python/object"),
    "key twice": ("preparation: {n_disks: 20}\npreparation: {n_disks: 30}\n", "written twice"),
}


@pytest.mark.parametrize("case", CONFIGS)
def test_prepare_refuses_a_bad_config_in_one_line(tmp_path, capsys, case):
    text, words = CONFIGS[case]
    (tmp_path / "c.yaml").write_text(text)
    rc, out, err = _run_cli(capsys, "prepare", "fill", "--seed", "1", "--config",
                            tmp_path / "c.yaml", "--output", tmp_path / "fill.nc")
    assert rc == 1 and "--config" in err and words in err, err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "fill.nc").exists()


def test_prepare_refuses_a_seed_past_the_files_before_any_work(tmp_path, capsys):
    rc, out, err = _run_cli(capsys, "prepare", "fill", "--seed", "99999999999999999999",
                            "--set", "n_disks=20", "--output", tmp_path / "fill.nc")
    assert rc == 1 and "--seed" in err and len(err.strip().splitlines()) == 1 and out == ""


@pytest.mark.parametrize("options, words", [
    (["--kv", "1e12"], "--scheme implicit"),
    (["--safety-factor", "1e-12"], "--scheme implicit"),
    (["--kv", "0"], "--kv"),
    (["--scheme", "implicit", "--safety-factor", "1e-12"], "a larger --safety-factor"),
])
def test_experiment_refuses_a_run_the_workflow_refuses(tmp_path, small_stages, capsys, options,
                                                       words):
    sample = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    rc, out, err = _run_cli(capsys, "experiment", "--sample", sample, "--output",
                            tmp_path / "o.nc", *options)
    assert rc == 1 and words in err and len(err.strip().splitlines()) == 1, err
    assert "interval 1" not in out and not (tmp_path / "o.nc").exists()
    if options[0] != "--kv" or options[1] != "0":
        assert "steps" in err and "more than 1e+09" in err


def test_experiment_from_a_fill_sample_is_one_line(tmp_path, small_stages, capsys):
    sample = io.write_sample(small_stages["fill"], tmp_path / "fill.nc")
    rc, out, err = _run_cli(capsys, "experiment", "--sample", sample, "--output", tmp_path / "o.nc")
    assert rc == 1 and "relaxed" in err and str(sample) in err and len(err.strip().splitlines()) == 1


def test_overhead_of_no_run_is_one_line(tmp_path, capsys):
    rc, out, err = _run_cli(capsys, "overhead", tmp_path / "nonexistent")
    assert rc == 1 and "nonexistent" in err and len(err.strip().splitlines()) == 1


def test_a_fifo_as_the_sample_is_refused_not_read(tmp_path):
    os.mkfifo(tmp_path / "s.nc")
    r = subprocess.run([sys.executable, "-m", "floedem", "experiment", "--sample",
                        str(tmp_path / "s.nc"), "--output", str(tmp_path / "o.nc")],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 1 and "not a regular file" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_a_write_past_the_file_size_limit_names_it(tmp_path):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))

    r = subprocess.run([sys.executable, "-m", "floedem", "prepare", "fill", "--seed", "1", "--set",
                        "n_disks=100", "--output", str(tmp_path / "fill.nc")],
                       capture_output=True, text=True, timeout=120, preexec_fn=limit,
                       cwd=tmp_path)
    assert r.returncode == 1 and "file size limit" in r.stderr and "ulimit -f" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "fill.nc").exists()


def test_a_package_without_its_kernel_says_so_in_one_line():
    # as the ``floedem`` command's entry point starts: from floedem.cli import main
    r = subprocess.run([sys.executable, "-c", "import sys; sys.modules['floedem._kernel'] = None; "
                        "from floedem.cli import main"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode != 0 and "the kernel is not built: run make install" in r.stderr
    assert "circular import" not in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_package_without_its_kernel_is_still_an_import_error_to_catch():
    code = ("import sys; sys.modules['floedem._kernel'] = None\n"
            "try:\n    import floedem\nexcept ImportError as e:\n    print('caught', e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.startswith("caught the kernel is not built"), r


# --- the full text of a failure in the log the one line names ---------------------------------

def test_a_failure_writes_its_full_text_to_the_log_it_names(tmp_path, capsys):
    (tmp_path / "c.yaml").write_text("preparation: {n_disks: 20, kn: -1}\n")
    log = tmp_path / "run" / "my.log"
    log.parent.mkdir()
    for _ in range(2):
        rc, out, err = _run_cli(capsys, "prepare", "fill", "--seed", "1", "--config",
                                tmp_path / "c.yaml", "--output", tmp_path / "fill.nc",
                                "--log", log)
        assert rc == 1 and len(err.strip().splitlines()) == 1, err
        assert f"full text in {log}" in err and "preparation.kn" in err
    text = log.read_text()
    assert text.count("--- ") == 2 and "floedem prepare fill --seed 1" in text  # appended
    assert "Traceback (most recent call last)" in text and "config_file.py" in text
    # the schema's whole verdict, which the one line leaves out
    assert "Failed validating" in text and "On instance" in text and "Failed" not in err


def test_the_default_log_is_in_the_working_directory_and_only_on_failure(tmp_path, capsys,
                                                                          monkeypatch):
    import importlib
    from floedem import cli

    monkeypatch.setattr(cli, "LOG", importlib.reload(cli).LOG)  # the default, not conftest's
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run_cli(capsys, "overhead", tmp_path / "nothing_here")
    assert rc == 1 and "full text in floedem.log" in err
    assert "Traceback" in (tmp_path / "floedem.log").read_text()
    (tmp_path / "floedem.log").unlink()
    rc, out, err = _run_cli(capsys, "prepare", "fill", "--seed", "1", "--set", "n_disks=20",
                            "--output", tmp_path / "fill.nc")
    assert rc == 0 and not (tmp_path / "floedem.log").exists()


def test_a_log_that_cannot_be_written_does_not_hide_the_error(tmp_path, capsys):
    rc, out, err = _run_cli(capsys, "overhead", tmp_path / "nothing_here", "--log",
                            tmp_path / "no_folder" / "x.log")
    assert rc == 1 and "no log written" in err and "nothing_here" in err
    assert len(err.strip().splitlines()) == 1


# --- the command line's outputs record their inputs with their digests ------------------------

def test_the_cli_outputs_record_their_inputs_digests(tmp_path, small_stages, capsys):
    from floedem.data import digests

    (tmp_path / "c.yaml").write_text("preparation: {n_disks: 20}\n")
    fill, compact = tmp_path / "fill.nc", tmp_path / "compact.nc"
    assert _run_cli(capsys, "prepare", "fill", "--seed", "1", "--config", tmp_path / "c.yaml",
                    "--output", fill)[0] == 0
    assert _run_cli(capsys, "prepare", "compact", "--seed", "1", "--config",
                    tmp_path / "c.yaml", "--input", fill, "--output", compact)[0] == 0
    record = digests.header(compact)[1].splitlines()
    assert sorted(line.split(" ", 1)[1] for line in record) == sorted([str(fill),
                                                                       str(tmp_path / "c.yaml")])
    assert f"{digests.file_digest(fill)} {fill}" in record
    sample, run = tmp_path / "s.nc", tmp_path / "run.nc"
    io.write_sample(small_stages["relax"], sample)
    assert _run_cli(capsys, "experiment", "--sample", sample, "--e-v", "-0.02", "--duration",
                    "0.004", "--interval", "0.002", "--output", run)[0] == 0
    assert digests.header(run)[1] == f"{digests.file_digest(sample)} {sample}"
    io.check_inputs([compact, run])  # as made
    # an input replaced since: the product is refused naming it
    io.write_sample(small_stages["fill"], sample)
    with pytest.raises(io.ChangedInputError, match=r"run\.nc: made from .*s\.nc, which changed"):
        io.check_inputs([run])
