"""``robot-emu serve --record FILE.mcap --foxglove [PORT]``: a served robot recorded and shown live.

The program on ``/dev/i2c-1`` is another process, so what is recorded is what
the emulator sees: the bus (decoded frames and the readings the program got),
the truth and the fault log. Every message goes to the file and the live
server alike, fed under the served robot's lock (the bus's wire log and the sampling clock event already run under it).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

import click

DEFAULT_FOXGLOVE_PORT = 8765  # Foxglove's default for a WebSocket connection


def served_recording_options(fn: Callable[..., Any]) -> Callable[..., Any]:
    fn = click.option("--foxglove", "foxglove_port", type=click.IntRange(0, 65535), is_flag=False,
                      flag_value=DEFAULT_FOXGLOVE_PORT, default=None, metavar="[PORT]",
                      help=f"live Foxglove WebSocket server on 127.0.0.1 (default port "
                           f"{DEFAULT_FOXGLOVE_PORT}; 0 picks a free one)")(fn)
    fn = click.option("--record", type=click.Path(dir_okay=False), default=None,
                      metavar="FILE.mcap", help="record the robot as MCAP (docs/recordings.md)")(fn)
    return fn


@contextlib.contextmanager
def served_recording(robot: Any, record: str | None, foxglove_port: int | None) -> Iterator[Any]:
    """Records ``robot`` (a ServedRobot of an Emulator) for the duration of the block."""
    if record is None and foxglove_port is None:
        yield None
        return
    if robot.emulator is None:
        raise click.ClickException("--record and --foxglove need an emulated robot")
    from emulator.recording.recorder import RecordingUnavailable, _sdk
    from emulator.recording.session import EmulatorRecording

    try:
        _sdk()  # here, not as the worker's first answer: the install hint is the user's fix
        with robot.lock:
            session = EmulatorRecording(robot.emulator, record, foxglove_port=foxglove_port)
    # the SDK is missing, the file cannot be written, the port is taken
    except (RecordingUnavailable, OSError) as e:
        raise click.ClickException(str(e)) from None
    if session.port is not None:
        click.echo(f"robot-emu: Foxglove live view on ws://127.0.0.1:{session.port}", err=True)
    try:
        yield session
    finally:
        try:
            with robot.lock:
                session.close()
        except OSError as failed:  # the writer failed during the run
            raise click.ClickException(str(failed)) from None
