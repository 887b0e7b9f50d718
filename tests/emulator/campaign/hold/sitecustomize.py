"""Holds a campaign's runs in the test's hands, in every process the campaign starts.

A test that interrupts or kills a campaign "after one run" must not race the runs: on a
fast machine the whole campaign is over before the signal. With this directory first on
PYTHONPATH (the campaign's processes and its Dask or pool workers inherit it), a run whose
seed is not in ``ROBOT_FIL_TEST_RUN_SEEDS`` (comma-separated) never ends: it is what the
test interrupts or kills. The runs of the listed seeds go as usual.
"""

from __future__ import annotations

import os
import time

SEEDS = os.environ.get("ROBOT_FIL_TEST_RUN_SEEDS")

if SEEDS is not None:
    from emulator.campaign import jobs

    allowed = {int(s) for s in SEEDS.split(",") if s}
    real_run = jobs._run

    def held_run(job: jobs.RunJob) -> dict:
        if job.seed in allowed:
            return real_run(job)
        while True:  # short sleeps: the run's own wall-clock limit can still end it
            time.sleep(0.05)

    jobs._run = held_run
