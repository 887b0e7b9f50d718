"""``robot-emu explore``: search the fault space for the smallest schedule that breaks a
property of the run (docs/explore.md).

The pieces, each with one job: ``prop`` (the property language, checked before any run),
``runs`` (one schedule's run, here or on the campaign engine's workers, each once),
``search`` (Hypothesis drives generation and shrinking within the budget), ``report``
(the reproducer: a pasteable command, a scenario file, the JSON) and ``cli``. Top layer:
it drives the host against the emulator, through the run command's ``run_job``.
"""
