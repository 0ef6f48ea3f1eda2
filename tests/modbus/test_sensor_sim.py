#!/usr/bin/python3
"""modbus_sensor_sim (the simulated sensor as a program) read and driven by mbpoll, another
Modbus master: values, a changed value, an injected exception, the probe coil, clean exit on
SIGTERM. Waits for the program's READY line; stops it by PID.

  test_sensor_sim.py PATH/TO/modbus_sensor_sim
"""
import os
import signal
import subprocess
import sys
import tempfile

CONFIG = """
[modbus gw]
type = tcp
host = 127.0.0.1
port = 1502

[sensor gauge]
bus = gw
address = 100
type = int32
word_order = little
scale = 1e-6
axis = x
stroke_m = 0.01
extend_coil = 3
in_range_input = 4
"""


def mbpoll(port, *args):
    cmd = ["mbpoll", "-m", "tcp", "-p", str(port), "-a", "1", "-0", "-1", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=20)
    return r.returncode, r.stdout + r.stderr


def value(port, ref, kind):
    rc, out = mbpoll(port, "-r", str(ref), "-t", kind, "127.0.0.1")
    tag = f"[{ref}]:"
    if rc != 0 or tag not in out:
        raise AssertionError(f"mbpoll failed ({rc}): {out}")
    return float(out.split(tag, 1)[1].split()[0])


def expect(cond, what):
    if not cond:
        raise AssertionError(what)


def main():
    sim = sys.argv[1]
    with tempfile.NamedTemporaryFile("w", suffix=".conf", delete=False) as f:
        f.write(CONFIG)
        path = f.name
    p = subprocess.Popen([sim, path, "gauge", "--port", "0", "--value", "0.001666"],
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        ready = p.stdout.readline()
        expect(ready.startswith("READY port="), f"no READY line: {ready!r}")
        port = int(ready.split("=")[1])

        expect(value(port, 100, "4:int") == 1666, "int32 little endian: 1666 um")
        expect(value(port, 4, "1") == 1, "in range")

        def cmd(line):
            p.stdin.write(line + "\n")
            p.stdin.flush()
            answer = p.stdout.readline().strip()
            expect(answer == "OK", f"{line}: {answer}")

        cmd("value 0.002")
        expect(value(port, 100, "4:int") == 2000, "changed value")
        cmd("value 0.02")  # beyond the 10 mm stroke: the in-range input drops
        expect(value(port, 4, "1") == 0, "out of range")
        cmd("fault exception:sensor:4:1")
        rc, out = mbpoll(port, "-r", "100", "-t", "4:int", "127.0.0.1")
        expect("failure" in out.lower(), f"exception 4 expected: {out}")
        cmd("clear")

        rc, out = mbpoll(port, "-r", "3", "-t", "0", "127.0.0.1", "1")
        expect(rc == 0, f"coil write: {out}")
        expect(p.stdout.readline().strip() == "COIL 1", "coil callback")
        expect(value(port, 3, "0") == 1, "coil reads back")

        p.send_signal(signal.SIGTERM)
        expect(p.wait(timeout=10) == 0, "clean exit on SIGTERM")
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.unlink(path)
    print("test_sensor_sim: ok")


if __name__ == "__main__":
    main()
