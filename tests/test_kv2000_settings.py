"""kernel/tools/kv2000_settings.py --compare: the errors of one setting's runs against a
reference's, on synthetic runs with known errors."""
import importlib.util
import json
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "kv2000_settings", Path(__file__).parents[1] / "kernel" / "tools" / "kv2000_settings.py")
tool = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(tool)


def _write(path, rows):
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def test_compare_reports_the_errors_relative_to_the_reference_mean_stress(tmp_path):
    base = dict(orientation="x", steps=10, kernel_s=1.0, chatter=0.0)
    ref = [dict(base, seed=1, e_v=0.0, sigma_c=10.0, sigma_v=6.0, flagged=0, step_check_change=0),
           dict(base, seed=2, e_v=0.0, sigma_c=10.0, sigma_v=6.0, flagged=0, step_check_change=0)]
    # seed 1: sigma_c off by 0.24 -> mean stress and sigma1' off by 0.12 = 1.5% of 8;
    # seed 2: sigma_c and sigma_v both off by 0.04 -> mean 0.5%, sigma1' 0
    runs = [dict(ref[0], sigma_c=10.24, flagged=1, step_check_change=0.004, kernel_s=3.0),
            dict(ref[1], sigma_c=10.04, sigma_v=6.04)]
    line = tool.compare(_write(tmp_path / "a.jsonl", runs), _write(tmp_path / "b.jsonl", ref))
    assert line == ("2 runs: largest error mean stress 1.50%, sigma1' 1.50%, past 1%: 1, "
                    "flagged: 1, largest half-step change 0.0040, kernel s per run 2.00")


def test_a_setting_must_be_named():
    with pytest.raises(SystemExit):
        tool.main([])
    assert "implicit0.3" in tool.SETTINGS and tool.SETTINGS["implicit0.3"]["scheme"] == "implicit"
