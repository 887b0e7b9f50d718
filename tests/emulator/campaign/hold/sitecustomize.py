"""Holds a campaign's runs in the test's hands, in every process the campaign starts.

A test that interrupts or kills a campaign "after one run" must not race the runs: on a
fast machine the whole campaign is over before the signal. With this directory first on
PYTHONPATH (the campaign's processes and its Dask or pool workers inherit it), a run whose
seed is not in ``ROBOT_FIL_TEST_RUN_SEEDS`` (comma-separated) waits until the file
``ROBOT_FIL_TEST_RELEASE`` exists (forever when that is not set), then runs as usual: the
test interrupts or kills the campaign while it waits, and releases it when the test no
longer cares (an engine that waits for its running task to end before it closes). The runs
of the listed seeds go as usual.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

SEEDS = os.environ.get("ROBOT_FIL_TEST_RUN_SEEDS")
RELEASE = os.environ.get("ROBOT_FIL_TEST_RELEASE")

if SEEDS is not None:
    from emulator.campaign import jobs

    allowed = {int(s) for s in SEEDS.split(",") if s}
    real_run = jobs._run

    def held_run(job: jobs.RunJob) -> dict:
        while job.seed not in allowed and not (RELEASE and Path(RELEASE).exists()):
            time.sleep(0.05)  # short sleeps: the run's own wall-clock limit can still end it
        return real_run(job)

    jobs._run = held_run
