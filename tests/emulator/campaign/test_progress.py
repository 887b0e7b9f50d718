"""robot-emu campaign's progress: in a log (no terminal) it says where the campaign stands."""

import pytest

from emulator.campaign.cli import _Progress


@pytest.mark.parametrize(("outcomes", "last"), [
    (["completed"] * 3, "campaign: 3/3 runs, 0 failed, "),
    (["completed", "timeout", "error"], "campaign: 3/3 runs, 2 failed (1 error, 1 timeout), "),
])
def test_a_campaign_in_a_log_ends_with_where_it_stood(capsys, outcomes, last):
    progress = _Progress()
    progress.start(len(outcomes), 0)
    for outcome in outcomes:
        progress.row({"outcome": outcome})
    progress.close()
    lines = capsys.readouterr().err.splitlines()
    assert lines and lines[-1].startswith(last)


def test_resuming_says_so_and_a_finished_campaign_draws_nothing(capsys):
    progress = _Progress()
    progress.start(4, 4)
    progress.close()
    assert capsys.readouterr().err == "resuming: 4 of 4 runs already in the results\n"
