"""Motion: the thesis's command scripts and the fixed-rate loop that executes them."""

from host.motion.executor import Executor, MotionConfig, MotionError, TickRecord
from host.motion.interfaces import Drive, EncoderReading, Imu, ImuReading
from host.motion.script import ScriptError, ScriptLine, load_script, parse_command, parse_script

__all__ = [
    "Drive",
    "EncoderReading",
    "Executor",
    "Imu",
    "ImuReading",
    "MotionConfig",
    "MotionError",
    "ScriptError",
    "ScriptLine",
    "TickRecord",
    "load_script",
    "parse_command",
    "parse_script",
]
