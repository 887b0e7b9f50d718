"""Unchanged programs on the emulated /dev/i2c-1 (umockdev), and robot-emu serve/exec/ctl.

The issue's acceptance checks: i2cdetect, i2ctransfer, a fortified C client,
smbus2 scripts and robot-host, each as a separate process on the emulated bus.
"""

from __future__ import annotations

import errno
import json
import logging
import re
import shlex
import subprocess
import sys

import pytest

import protocol

from .conftest import (
    BLOCK,
    BLOCK_REG,
    REG_ADDR,
    REPO,
    ROBOT_EMU,
    needs_binary,
    needs_umockdev,
    serving,
)

try:
    import emulator.emulator  # noqa: F401

    EMULATOR_MISSING = None
except ImportError as e:  # only while the Emulator is being built
    EMULATOR_MISSING = f"emulator.emulator is not there yet ({e})"
needs_emulator = pytest.mark.skipif(EMULATOR_MISSING is not None, reason=EMULATOR_MISSING or "")

# every test drives processes: pytest-timeout stops one that hangs, the processes themselves
# have no wall-clock limits (a slow machine only makes them slower)
pytestmark = [needs_umockdev, pytest.mark.timeout(300)]

ROBOT_HOST = [sys.executable, "-m", "host.cli"]


def robot_exec(*command: str, extra: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    return subprocess.run([*ROBOT_EMU, "exec", *extra, "--", *command], capture_output=True, text=True,
                          cwd=REPO)


def run_client(robot, code: str) -> subprocess.CompletedProcess:
    """A Python client process (smbus2) on the served bus."""
    return subprocess.run([sys.executable, "-c", code], env=robot.env(), capture_output=True,
                          text=True)


# -- the i2c-dev interface through umockdev, on a small rig ----------------------------------------
SMBUS2_SCRIPT = f"""
import json, smbus2
out = []
with smbus2.SMBus(1) as b:
    out.append(b.read_byte_data({REG_ADDR}, 0x10))
    b.write_byte_data({REG_ADDR}, 0x60, 0x99)
    out.append(b.read_byte_data({REG_ADDR}, 0x60))
    out.append(b.read_word_data({REG_ADDR}, 0x10))
    out.append(b.read_block_data({REG_ADDR}, {BLOCK_REG}))
    out.append(b.read_i2c_block_data({REG_ADDR}, 0x10, 8))
    b.write_i2c_block_data({REG_ADDR}, 0x70, [1, 2, 3])
    out.append(b.read_i2c_block_data({REG_ADDR}, 0x70, 3))
    w, r = smbus2.i2c_msg.write(0x10, [1, 0, 1]), smbus2.i2c_msg.read(0x10, 9)
    b.i2c_rdwr(w, r)
    out.append(list(r))
    for addr in (0x20, 0x10):
        try:
            b.write_quick(addr)
            out.append("ack")
        except OSError as e:
            out.append(e.errno)
    try:
        b.i2c_rdwr(*[smbus2.i2c_msg.write({REG_ADDR}, [0])] * 43)
    except OSError as e:
        out.append(e.errno)
print(json.dumps(out))
"""


def test_smbus2_script_sees_the_rig(served):
    robot, _ = served
    proc = run_client(robot, SMBUS2_SCRIPT)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    identify = bytes(out[6])
    assert out[:6] == [0x10, 0x99, 0x10 | 0x11 << 8, list(BLOCK), list(range(0x10, 0x18)), [1, 2, 3]]
    assert protocol.parse_response("IDENTIFY", identify)["fw_major"] == 2
    assert out[7:] == [errno.EREMOTEIO, "ack", errno.EINVAL]


def test_clients_see_time_pass(served):
    robot, _ = served
    before = robot.clock.now()
    proc = run_client(robot, "import smbus2; smbus2.SMBus(1).write_quick(0x10)")
    assert proc.returncode == 0, proc.stderr
    assert robot.clock.now() > before  # paced: the robot lived while the client ran


def test_a_handler_failure_is_eio_and_logged(served, caplog):
    robot, _ = served

    def broken(msgs):
        raise RuntimeError("model bug")

    robot.devnode.engine.transfer = broken
    with caplog.at_level(logging.ERROR, logger="emulator.devnode.server"):
        proc = run_client(robot, "import smbus2\ntry:\n    smbus2.SMBus(1).read_byte(0x10)\n"
                                 "except OSError as e:\n    print(e.errno)")
    assert proc.stdout.strip() == str(errno.EIO), proc.stderr
    assert robot.devnode.errors == 1
    assert "model bug" in caplog.text


# -- the acceptance tests, against the real Emulator via robot-emu exec -------------------
@needs_emulator
@needs_binary("i2cdetect")
def test_i2cdetect_shows_exactly_the_three_devices():
    proc = robot_exec("i2cdetect", "-y", "1")
    assert proc.returncode == 0, proc.stderr
    found = set()
    for line in proc.stdout.splitlines()[1:]:
        _row, _, cells = line.partition(":")
        found.update(int(tok, 16) for tok in re.findall(r"\b[0-9a-f]{2}\b", cells))
    assert found == {0x10, 0x11, 0x48}, proc.stdout


@needs_emulator
@needs_binary("i2cget")
def test_i2cget_with_pec_gets_the_kernels_answers():
    # PEC is set (I2C_FUNCS advertises it), the plain read works, and the ADC, which knows
    # nothing of PEC, fails the PEC check: i2c-tools says "Read failed", as on a Pi
    proc = robot_exec("sh", "-c", "i2cget -y 1 0x48 0 b; i2cget -y 1 0x48 0 bp")
    assert re.fullmatch(r"0x[0-9a-f]{2}\n", proc.stdout), proc.stdout
    assert "Could not set PEC" not in proc.stderr
    assert "Read failed" in proc.stderr


@needs_emulator
@needs_binary("i2ctransfer")
def test_i2ctransfer_identify():
    proc = robot_exec("i2ctransfer", "-y", "1", "w3@0x10", "0x01", "0x00", "0x01", "r9@0x10")
    assert proc.returncode == 0, proc.stderr
    raw = bytes(int(t, 16) for t in proc.stdout.split())
    assert len(raw) == 9
    fields = protocol.parse_response("IDENTIFY", raw)  # checks CODE, LEN and CHK
    assert (fields["module"], fields["protocol"], fields["capabilities"]) == (0x4D, 1, 0)


C_CLIENT = r"""
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <unistd.h>
#include <linux/i2c-dev.h>

/* IDENTIFY through write() + read(); the read count comes from argv so that the
   fortified build cannot prove it safe and calls __read_chk. */
static void identify(int fd, size_t n)
{
    unsigned char req[3] = {0x01, 0x00, 0x01};
    unsigned char buf[64];
    if (write(fd, req, sizeof req) != (ssize_t)sizeof req) {
        printf("write errno %d\n", errno);
        return;
    }
    ssize_t got = read(fd, buf, n);
    printf("read %zd:", got);
    for (ssize_t i = 0; i < got; i++)
        printf(" %02x", buf[i]);
    printf("\n");
}

int main(int argc, char **argv)
{
    size_t n = argc > 1 ? (size_t)atoi(argv[1]) : 9;
    int motor = open("/dev/i2c-1", O_RDWR), sensor = open("/dev/i2c-1", O_RDWR), none = open("/dev/i2c-1", O_RDWR);
    if (motor < 0 || sensor < 0 || none < 0 || ioctl(motor, I2C_SLAVE, 0x10) < 0
        || ioctl(sensor, I2C_SLAVE, 0x11) < 0 || ioctl(none, I2C_SLAVE, 0x20) < 0) {
        printf("setup errno %d\n", errno);
        return 2;
    }
    identify(motor, n);   /* each file keeps its own address */
    identify(sensor, n);
    identify(none, n);
    return 0;
}
"""


@needs_emulator
def test_fortified_c_client(tmp_path):
    src, exe = tmp_path / "client.c", tmp_path / "client"
    src.write_text(C_CLIENT)
    subprocess.run(["gcc", "-O2", "-D_FORTIFY_SOURCE=2", "-o", str(exe), str(src)], check=True)
    symbols = subprocess.run(["nm", "-D", str(exe)], capture_output=True, text=True).stdout
    assert "__read_chk" in symbols  # the test exercises the wrapper, not plain read()
    proc = robot_exec(str(exe), "9")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 3, proc.stdout
    modules = []
    for line in lines[:2]:
        count, _, hexbytes = line.removeprefix("read ").partition(":")
        assert count == "9", line
        modules.append(protocol.parse_response("IDENTIFY", bytes.fromhex(hexbytes))["module"])
    assert modules == [0x4D, 0x53]
    assert lines[2] == f"write errno {errno.EREMOTEIO}"


@needs_emulator
def test_robot_host_identify():
    proc = robot_exec(*ROBOT_HOST, "--bus", "1", "identify")
    assert proc.returncode == 0, proc.stderr
    assert "motor controller" in proc.stdout and "sensor module" in proc.stdout


@needs_emulator
def test_robot_host_run_moves_the_robot(tmp_path):
    script = tmp_path / "forward.txt"
    script.write_text("FORWARD(100, 100)\nSTOP()\n")
    host = shlex.join([*ROBOT_HOST, "--bus", "1", "run", str(script), "--calibration-samples", "50"])
    ctl = shlex.join([*ROBOT_EMU, "ctl", "pose"])
    proc = robot_exec("sh", "-c", f"{host} >&2 && {ctl}")
    assert proc.returncode == 0, proc.stderr
    pose = json.loads(proc.stdout)
    assert 0.08 < pose["x_m"] < 0.12, pose  # truth, not the host's estimate
    assert abs(pose["y_m"]) < 0.02


@needs_emulator
@needs_binary("i2cdetect")
def test_a_fault_injected_over_the_control_channel_reaches_the_bus():
    ctl = shlex.join([*ROBOT_EMU, "ctl", "fault", "nack", "address=16"])
    log = shlex.join([*ROBOT_EMU, "ctl", "faultlog"])
    proc = robot_exec("sh", "-c", f"{ctl} >/dev/null && i2cdetect -y 1 >&2 && {log}")
    assert proc.returncode == 0, proc.stderr
    assert "10: -- 11" in proc.stderr  # 0x10 no longer acknowledges
    kinds = [entry["kind"] for entry in json.loads(proc.stdout)]
    assert kinds[0] == "nack:armed" and "nack" in kinds[1:]


# waits until the served robot says it has run for a while (its own clock, not the wall's),
# then arms a NACK window through `robot-emu ctl`, scans the bus and reads the fault log
CTL_ON_A_ROBOT_THAT_RAN = f"""
import json, subprocess, sys, time
from emulator.control import ControlClient
ctl = {[*ROBOT_EMU, "ctl"]!r}
with ControlClient() as robot:
    while robot.call("status")["time_s"] < 1.0:
        time.sleep(0.01)
    before_s = robot.call("status")["time_s"]
subprocess.run([*ctl, "fault", "nack", "address=0x10", "duration_s=3600"], check=True,
               stdout=subprocess.DEVNULL)
scan = subprocess.run(["i2cdetect", "-y", "1"], capture_output=True, text=True, check=True)
log = subprocess.run([*ctl, "faultlog"], capture_output=True, text=True, check=True)
print(json.dumps({{"before_s": before_s, "scan": scan.stdout, "log": json.loads(log.stdout)}}))
"""


@needs_emulator
@needs_binary("i2cdetect")
def test_ctl_fault_times_count_from_the_served_robots_now():
    # a window given without start_s starts now: on a robot that has run for a while, a
    # window counted from the robot's start would be long past and the fault would do nothing
    proc = robot_exec(sys.executable, "-c", CTL_ON_A_ROBOT_THAT_RAN)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    seen = json.loads(proc.stdout)
    assert "10: -- 11" in seen["scan"], seen
    armed = seen["log"][0]
    assert armed["kind"] == "nack:armed" and armed["start_s"] >= seen["before_s"] >= 1.0, seen


@needs_emulator
@needs_binary("i2cdetect")
def test_exec_takes_fault_flags():
    proc = robot_exec("i2cdetect", "-y", "1", extra=("--fault", "nack:address=0x11"))
    assert proc.returncode == 0, proc.stderr
    assert "10: 10 -- " in proc.stdout


@needs_emulator
@pytest.mark.parametrize("status", [0, 3])
def test_exec_exits_with_the_commands_status(status):
    assert robot_exec("sh", "-c", f"exit {status}").returncode == status


@needs_emulator
@pytest.mark.parametrize("args,rc,message", [
    (["exec"], 2, "give the command after '--'"),
    (["exec", "no-such-scenario", "--", "true"], 1, "cannot read scenario"),
    (["ctl", "--socket", "/nonexistent/control.sock", "status"], 1, "control socket"),
    (["ctl", "battery"], 2, "VOLTS"),
    (["ctl", "fault", "nack", "address"], 2, "KEY=VALUE"),
    (["exec", "--fault", "corrupt:address=0x10,rate=abc", "--", "true"], 1,
     "Error: --fault corrupt: rate='abc' is not a number"),
    (["serve", "--fault", "nack:address=0x10,start_s=nan"], 1,
     "Error: --fault nack: start_s=nan is not a finite number"),
    (["serve", "--control", "/nonexistent/control.sock"], 1, "Error: control socket /nonexistent"),
    (["serve", "--control", "README.md"], 1, "the path exists and is not a socket"),
    (["serve", "--capture", "/nonexistent/x.pcap"], 1, "Error: cannot write the capture /nonexistent"),
    (["exec", "--capture", "/nonexistent/x.pcap", "--", "true"], 1,
     "Error: cannot write the capture /nonexistent"),
    (["serve", "--env-file", "/nonexistent/env.sh"], 1, "Error: --env-file /nonexistent/env.sh: no directory"),
])
def test_cli_mistakes_are_one_line_errors(args, rc, message):
    proc = subprocess.run([*ROBOT_EMU, *args], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == rc and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr


@needs_emulator
def test_a_live_control_socket_is_not_taken_over(tmp_path):
    sock = tmp_path / "control.sock"
    with serving(tmp_path, "--control", str(sock)) as (env, _):
        second = subprocess.run([*ROBOT_EMU, "serve", "--control", str(sock)],
                                capture_output=True, text=True, cwd=REPO)
        assert second.returncode == 1, second.stderr
        assert "a running robot serves it" in second.stderr and "Traceback" not in second.stderr
        # the first server still answers on its socket
        ctl = subprocess.run([*ROBOT_EMU, "ctl", "--socket", str(sock), "status"],
                             capture_output=True, text=True, cwd=REPO, env=env)
        assert ctl.returncode == 0, ctl.stderr


@needs_emulator
def test_a_stale_control_socket_is_reused(tmp_path):
    import socket as socket_module

    sock = tmp_path / "control.sock"
    dead = socket_module.socket(socket_module.AF_UNIX, socket_module.SOCK_STREAM)
    dead.bind(str(sock))
    dead.close()  # the file stays, nobody listens: what a killed server leaves
    with serving(tmp_path, "--control", str(sock)) as (env, _):
        assert env["ROBOT_EMU_CONTROL"] == str(sock)


@needs_emulator
def test_serve_then_clients_and_ctl(tmp_path):
    env_file = tmp_path / "env.sh"
    capture = tmp_path / "serve.pcap"
    with serving(tmp_path, "--env-file", str(env_file), "--capture", str(capture)) as (env, _):
        # written before serve prints the same lines
        assert f"UMOCKDEV_DIR={shlex.quote(env['UMOCKDEV_DIR'])}" in env_file.read_text()
        host = subprocess.run([*ROBOT_HOST, "--bus", "1", "identify"], env=env, capture_output=True,
                              text=True)
        assert host.returncode == 0, host.stdout + host.stderr
        status = subprocess.run([*ROBOT_EMU, "ctl", "status"], env=env, capture_output=True, text=True)
        assert status.returncode == 0, status.stdout + status.stderr
        assert json.loads(status.stdout)["addresses"] == [0x10, 0x11, 0x48], status.stdout
    from emulator.capture import read_pcap

    records = read_pcap(capture.read_bytes())
    assert {msg[0] >> 1 for _, _, _, msg in records} >= {0x10, 0x11}
