"""kernel/tools/profile_kernel.py: the parser of callgrind_annotate's inclusive listing."""

import importlib.util
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "kernel" / "tools" / "profile_kernel.py"
spec = importlib.util.spec_from_file_location("profile_kernel", TOOL)
profile_kernel = importlib.util.module_from_spec(spec)
spec.loader.exec_module(profile_kernel)

LISTING = """\
88,121,130 (100.0%) 1,711,618 (100.0%) 34,520 (100.0%)  PROGRAM TOTALS
73,919,768 (83.88%)   875,627 (51.16%) 15,304 (44.33%)  /src/cpp/Simd_avx2.cc:floedem::pairs_avx2(floedem::PairArgs const&, int, bool, floedem::PairSums&)
73,919,768 (83.88%)   875,627 (51.16%) 15,304 (44.33%)  src/cpp/Simd_avx2.cc:floedem::pairs_avx2(floedem::PairArgs const&, int, bool, floedem::PairSums&) [/site/_kernel.so]
 7,008,000 ( 7.95%)   800,900 (46.79%)  4,000 (11.59%)  src/cpp/Simd_avx2.cc:floedem::disks_avx2(floedem::DiskArgs const&, bool, bool, floedem::DiskSums&)
        .           namespace floedem {
"""


def test_inclusive_costs_are_read_by_name():
    assert profile_kernel._inclusive(LISTING, r"floedem::pairs_avx2\(") == (73919768, 875627, 15304)
    assert profile_kernel._inclusive(LISTING, r"floedem::disks_avx2\(") == (7008000, 800900, 4000)
    assert profile_kernel._inclusive(LISTING, "PROGRAM TOTALS") == (88121130, 1711618, 34520)


def test_a_zero_count_has_no_share():
    """callgrind_annotate prints a zero count as a bare "0" (no percentage) and no event as
    "."; the line still counts."""
    listing = (
        "7,440,840 (16.68%) 160,140 (44.33%)      0           kernel/cpp/Integrator.cc:long "
        "floedem::(anonymous namespace)::advance_disks<true>(floedem::DiskArgs const&, long, "
        "floedem::DiskSums&, bool&) [clone .constprop.0] [/site/_kernel.so]\n"
        "  400,000 ( 0.90%)       .               .           /usr/include/c++/12/bits/"
        "stl_algobase.h:long floedem::(anonymous namespace)::advance_disks<true>(...)\n")
    assert profile_kernel._inclusive(listing, r"advance_disks<") == (7440840, 160140, 0)
    assert profile_kernel._inclusive(listing, r"stl_algobase") == (400000, 0, 0)


def test_a_missing_name_costs_nothing():
    assert profile_kernel._inclusive(LISTING, r"advance_disks<") == (0, 0, 0)


def test_every_profiled_path_names_its_two_parts():
    assert list(profile_kernel.PARTS) == ["scalar", "avx2"]  # valgrind has no AVX-512
    assert all(set(p) == {"pairs", "disks"} for p in profile_kernel.PARTS.values())
