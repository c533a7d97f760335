"""The instruction counting of `target_tool.py bench` (make bench-firmware):
the exec log's per-call counts by function, the -icount counter ticks turned
into instructions, the marker overhead, and the check that the two counts
agree call for call. Fed with text, no emulator."""

import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[4]
SPEC = importlib.util.spec_from_file_location("target_tool", ROOT / "firmware" / "port" / "cortex-m" / "target_tool.py")
target_tool = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(target_tool)

PER = (1 << target_tool.ICOUNT_SHIFT) * target_tool.FPGA_COUNTER_HZ / 1e9


def trace(sym, pc=0x100):
    """One line of qemu's -d exec log for a block in function sym."""
    return f"Trace 0: 0x7f0000 [00000000/{pc:08x}/00000000/00000000] {sym}\n"


def test_exec_log_counts_each_call_by_function_without_the_markers():
    log = ([trace("bench_begin_motion_bls")] * 3 + [trace("motion_step")] * 5 + [trace("fx_hypot")] * 2
           + [trace("bench_end")] * 4 + [trace("main")] * 7
           + [trace("bench_begin_motion_bls")] + [trace("motion_step")] * 4 + [trace("bench_end")]
           + ["qemu: some other line\n"])
    segs = target_tool.count_segments(log)
    assert segs == {"motion_bls": [{"motion_step": 5, "fx_hypot": 2}, {"motion_step": 4}]}


def test_a_call_cut_off_by_the_end_of_the_log_is_not_counted():
    segs = target_tool.count_segments([trace("bench_begin_empty"), trace("main"), trace("bench_end"),
                                       trace("bench_begin_empty"), trace("main")])
    assert segs == {"empty": [{"main": 1}]}


@pytest.mark.parametrize("n", [0, 1, 10, 232, 1583, 99999])
def test_counter_ticks_are_whole_instructions(n):
    # The counter reads floor(time * 25 MHz) at both ends: a difference is n * 25.6 to within a tick.
    for ticks in {int(n * PER), int(n * PER) + 1, max(int(n * PER) - 1, 0)}:
        assert target_tool.ticks_to_instructions(ticks) == n


def test_ticks_between_two_instructions_are_refused():
    with pytest.raises(SystemExit, match="no whole number of instructions"):
        target_tool.ticks_to_instructions(int(232.5 * PER))


def test_icount_lines_parse_in_order_and_refuse_a_gap():
    text = (f"bls: after 3 steps\nICOUNT empty 0 {int(10 * PER)} {int(10 * PER)}\n"
            f"ICOUNT motion_bls 0 {int(1400 * PER)} {int(1390 * PER)}\nICOUNT motion_bls 2 {int(1200 * PER)}\n")
    assert target_tool.parse_icount(text) == {"empty": [10, 10], "motion_bls": [1400, 1390, 1200]}
    with pytest.raises(SystemExit, match="out of order"):
        target_tool.parse_icount(f"ICOUNT motion_bls 0 {int(5 * PER)}\nICOUNT motion_bls 3 {int(5 * PER)}\n")


def test_the_marker_overhead_must_be_constant_and_is_subtracted():
    counts, overhead = target_tool.net_counts({"empty": [10, 10, 10], "bls_step": [300, 290]}, "icount")
    assert overhead == 10
    assert counts == {"bls_step": [290, 280]}
    with pytest.raises(SystemExit, match="empty marker pair"):
        target_tool.net_counts({"empty": [10, 11], "bls_step": [300]}, "icount")
    with pytest.raises(SystemExit, match="empty marker pair"):
        target_tool.net_counts({"bls_step": [300]}, "exec log")


def test_the_two_counts_must_agree_call_for_call():
    log = {"motion_bls": [1384, 1200], "kin_inverse": [109]}
    assert target_tool.compare_counts(log, {"motion_bls": [1384, 1200], "kin_inverse": [109]}) == []
    bad = target_tool.compare_counts(log, {"motion_bls": [1384, 1201], "kin_inverse": [109]})
    assert len(bad) == 1 and bad[0].startswith("motion_bls: call 1: exec log 1200, icount 1201")
    short = target_tool.compare_counts(log, {"motion_bls": [1384], "kin_inverse": [109]})
    assert short == ["motion_bls: call 1: exec log 1200, icount - (calls 2 / 1)"]
