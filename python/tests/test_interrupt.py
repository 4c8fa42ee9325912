"""Ctrl-C stops every long call within a second (issue 24 item 9): each
call runs in a child Python process that is sent SIGINT once it is busy;
the child times the gap from the signal to the KeyboardInterrupt it
catches, then runs a short call to show the process is still sound."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

CHILD = textwrap.dedent(
    """
    import json, signal, sys, time
    import maglev
    sent = []
    def handler(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGINT, handler)
    print("ready", flush=True)
    call = {call}
    try:
        call()
        print(json.dumps({{"finished": True}}), flush=True)
    except KeyboardInterrupt:
        caught = time.time()
        with open(sys.argv[1]) as f:
            sent = float(f.read())
        after = maglev.stability("delayed_pd")["stable"]
        print(json.dumps({{"finished": False, "latency": caught - sent, "after": after}}), flush=True)
    """
)

# each is minutes of work when not interrupted
CALLS = {
    "stability_region": "lambda: maglev.stability_region('delayed_pd', 'tau', [0.01 + 1e-6 * i for i in range(3000)], 'kd', [100 + 0.01 * j for j in range(3000)])",
    "simulate": "lambda: maglev.simulate('beam_mode', 1e5, dt=0.01, rtol=1e-12, atol=1e-15)",
    "floquet_check": "lambda: maglev.floquet('aero_lift', set={'H': 1000}, nodes=60, check=200)",
    "ihb": "lambda: maglev.ihb('aero_lift', range=[1, 100], points=10000, harmonics=32, set={'H': 1000})",
    "sweep_points": "lambda: maglev._native.stability_points(maglev.Model('delayed_pd')._native, [], ['tau'], [0.01 + 1e-7 * i for i in range(10**6)])",
}


@pytest.mark.parametrize("name", sorted(CALLS))
def test_ctrl_c_interrupts_within_a_second(name, tmp_path):
    stamp = tmp_path / "sent"
    code = CHILD.format(call=CALLS[name])
    child = subprocess.Popen([sys.executable, "-c", code, str(stamp)], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(1.5)  # busy in the call
        stamp.write_text(repr(time.time()))
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
    r = json.loads(out.strip().splitlines()[-1])
    assert r["finished"] is False, f"{name} finished within 1.5 s: not a long call"
    assert r["latency"] < 1.0, f"{name}: {r['latency']:.3f} s from SIGINT to KeyboardInterrupt"
    assert r["after"] is True
    print(f"{name}: {1000 * r['latency']:.0f} ms from SIGINT to KeyboardInterrupt")
