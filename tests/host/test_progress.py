"""host.progress: a redrawn line on a terminal, a line every few seconds in a log."""

import io

import pytest

from host.progress import Progress


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def make(tty: bool, total: int = 10, enabled: bool = True):
    clock, out = FakeClock(), io.StringIO()
    return Progress("campaign", total, "runs", stream=out, tty=tty, every_s=5.0, now=clock,
                    enabled=enabled), clock, out


# (seconds after the start, done) of each update, and the lines a log then holds
LOG_CASES = [
    ([(1, 1), (2, 2), (3, 3)], ["campaign: 3/10 runs, 3 s, ETA 7 s"]),  # quick: only the last
    ([(1, 1), (6, 2), (7, 3), (12, 4)],
     ["campaign: 2/10 runs, 6 s, ETA 24 s", "campaign: 4/10 runs, 12 s, ETA 18 s"]),
    ([(5, 5), (10, 10)], ["campaign: 5/10 runs, 5 s, ETA 5 s", "campaign: 10/10 runs, 10 s"]),
    ([(8, 0)], ["campaign: 0/10 runs, 8 s"]),  # nothing done yet still says where it stood
    ([], []),  # no work began (a bad flag, say): nothing to report
]


@pytest.mark.parametrize(("updates", "lines"), LOG_CASES)
def test_a_log_gets_a_line_every_few_seconds_and_the_last(updates, lines):
    progress, clock, out = make(tty=False)
    for at_s, done in updates:
        clock.t = 100.0 + at_s
        progress.update(done)
    progress.close()
    assert out.getvalue().splitlines() == lines


def test_a_terminal_line_is_redrawn_and_erased_at_the_end():
    progress, clock, out = make(tty=True, total=4)
    clock.t = 102.0
    progress.update(1, "0 failed")
    progress.update(2, "1 failed (1 timeout)")
    progress.close()
    text = out.getvalue()
    assert "\n" not in text  # nothing left behind for the command's own output to follow
    first, second, last = text.split("\r")[1:4]
    assert first == f"campaign [{'#' * 7}{'.' * 23}] 1/4 runs  0 failed  ETA 6 s"
    assert second == f"campaign [{'#' * 15}{'.' * 15}] 2/4 runs  1 failed (1 timeout)  ETA 2 s"
    assert last == " " * len(second)  # the longest line drawn, blanked


def test_detail_goes_into_the_log_line():
    progress, clock, out = make(tty=False)
    clock.t = 106.0
    progress.update(3, "1 failed")
    assert out.getvalue() == "campaign: 3/10 runs, 1 failed, 6 s, ETA 14 s\n"


@pytest.mark.parametrize("tty", [True, False])
def test_disabled_says_nothing(tty):
    progress, clock, out = make(tty=tty, enabled=False)
    clock.t = 200.0
    progress.update(5)
    progress.close()
    assert out.getvalue() == ""
