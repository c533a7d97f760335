"""The progress display (tools/owmr/progress.py) off a terminal: plain lines, few of them."""

import io

from owmr import progress


class Log(io.StringIO):
    def isatty(self):
        return False


def test_off_a_terminal_one_plain_line_per_tenth(monkeypatch):
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 3600.0)
    out = Log()
    with progress.Progress(1000, stream=out) as bar:
        for n in range(0, 1001, 5):
            bar.update(n, f"distance {1000 - n} m")
    text = out.getvalue()
    assert "\r" not in text and "\033" not in text
    lines = text.splitlines()
    # The first line, one per 10 % (the last at 100 %), then the final state on close.
    assert 11 <= len(lines) <= 13, lines
    assert lines[0].startswith("0%") and "1000/1000" in lines[-1] and "distance 0 m" in lines[-1]


def test_off_a_terminal_every_few_seconds(monkeypatch):
    clock = [0.0]
    monkeypatch.setattr(progress.time, "monotonic", lambda: clock[0])
    out = Log()
    with progress.Progress(stream=out) as bar:  # no total: the status text alone
        for i in range(200):  # 20 s at 0.1 s
            clock[0] = i * 0.1
            bar.update(text=f"{clock[0]:.1f} s waiting")
    lines = out.getvalue().splitlines()
    assert 3 <= len(lines) <= 6, lines  # every LOG_INTERVAL_S (5 s), not every update
    assert all(line.endswith("s waiting") for line in lines)


def test_quiet_prints_nothing():
    out = Log()
    with progress.Progress(10, quiet=True, stream=out) as bar:
        bar.update(5, "half")
    assert out.getvalue() == ""


def test_a_result_line_between_updates():
    out = Log()
    with progress.Progress(stream=out) as bar:
        bar.update(text="1.0 s moving")
        bar.write("reached")
    assert "reached\n" in out.getvalue() and "\r" not in out.getvalue()
