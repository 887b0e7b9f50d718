"""Unchanged programs on an emulated /dev/i2c-1 (umockdev), paced to the wall clock.

See docs/devnode.md. The pieces: :mod:`.i2cdev` (the kernel's i2c-dev
semantics), :mod:`.server` (the umockdev handler), :mod:`.pacing` (virtual
time follows the wall clock), :mod:`.preload` (the ``__read_chk`` wrapper),
:mod:`.robot` (all of it around one robot, plus control channel and capture).
"""
