#!/usr/bin/env python3
"""tests/scripts/link_emulator_test.py: scripts/lib/link_emulator.py (cluster-test's slow link where the kernel has
no sch_netem) in its UDP mode on loopback, which shares the TAP mode's delay and loss: an echo server behind it, and
checks of the delay each way, the loss rate, a partition (loss 100) and its end, and the CONTROL.stats counts.
Needs no root; takes about 3 s. Exits 0 on success, 1 with the failed check. ctest: link_emulator."""

import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

EMULATOR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "lib", "link_emulator.py")
LOOPBACK = "127.0.0.1"


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def check(ok, what):
    if not ok:
        sys.exit("link_emulator_test: FAIL: " + what)
    print("link_emulator_test: ok: " + what, flush=True)


class Link:
    def __init__(self, folder):
        self.control = os.path.join(folder, "control")
        self.set(0, 0, signal_it=False)
        self.listen, target = free_port(), free_port()
        self.echo = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # the far end: sends every datagram back
        self.echo.bind((LOOPBACK, target))
        threading.Thread(target=self._echo, daemon=True).start()
        self.proc = subprocess.Popen([sys.executable, EMULATOR, self.control, "udp", str(self.listen), str(target)],
                                     stdout=subprocess.PIPE, text=True)
        check(self.proc.stdout.readline().strip() == "ready", "the emulator says ready")
        self.client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.client.bind((LOOPBACK, 0))

    def _echo(self):
        while True:
            data, sender = self.echo.recvfrom(65536)
            self.echo.sendto(data, sender)

    def set(self, delay_ms, loss_pct, signal_it=True):
        """The link's new delay and loss; returns the stats of the period that ends (frames, dropped)."""
        with open(self.control, "w") as f:
            f.write("%d %d\n" % (delay_ms, loss_pct))
        if not signal_it:
            return None
        stats = self.control + ".stats"
        os.remove(stats)
        self.proc.send_signal(signal.SIGHUP)
        deadline = time.monotonic() + 5
        while not os.path.exists(stats):  # written anew once the new values are in force
            if time.monotonic() > deadline:
                check(False, "CONTROL.stats rewritten within 5 s of a SIGHUP")
            time.sleep(0.01)
        with open(stats) as f:
            frames, dropped = map(int, f.read().split())
        return frames, dropped

    def exchange(self, count, wait_s):
        """Sends COUNT numbered datagrams through the link; returns {number: round trip in s} of those echoed."""
        sent, echoed = {}, {}
        for n in range(count):
            sent[n] = time.monotonic()
            self.client.sendto(b"%d" % n, (LOOPBACK, self.listen))
            time.sleep(0.001)
        self.client.settimeout(0.05)
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline and len(echoed) < count:
            try:
                data = self.client.recv(65536)
            except socket.timeout:
                continue
            echoed[int(data)] = time.monotonic() - sent[int(data)]
        return echoed

    def close(self):
        self.proc.kill()
        self.proc.wait()


def main():
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="link-emulator-test.") as folder:
        link = Link(folder)
        try:
            echoed = link.exchange(20, 2)
            check(len(echoed) == 20, "no delay, no loss: all 20 datagrams come back (%d)" % len(echoed))
            check(max(echoed.values()) < 0.25, "no delay: round trips under 250 ms (%.1f ms at most)"
                  % (1000 * max(echoed.values())))
            link.set(150, 0)
            echoed = link.exchange(20, 3)
            rtts = sorted(echoed.values())
            check(len(echoed) == 20, "delay 150 ms: all 20 come back (%d)" % len(echoed))
            check(0.3 <= rtts[0] < 0.5, "delay 150 ms each way: round trips 300 ms or more (%.0f-%.0f ms)"
                  % (1000 * rtts[0], 1000 * rtts[-1]))
            frames, dropped = link.set(0, 50)
            check(dropped == 0 and frames == 40, "stats of the delayed period: 40 frames, 0 dropped (%d, %d)"
                  % (frames, dropped))
            echoed = link.exchange(400, 1)
            frames, dropped = link.set(0, 100)
            # Each datagram crosses twice: comes back with probability 1/4 (mean 100 of 400, sd 8.7).
            check(60 <= len(echoed) <= 140, "loss 50 %% each way: about a quarter come back (%d of 400)"
                  % len(echoed))
            # 400 frames in, and back those that got through the first time (about 200).
            check(520 <= frames <= 680 and 0.35 <= dropped / frames <= 0.65,
                  "stats of the lossy period: about 600 frames, half of them dropped (%d, %d)" % (frames, dropped))
            echoed = link.exchange(20, 0.5)
            check(not echoed, "loss 100 (a partition): nothing comes back (%d)" % len(echoed))
            frames, dropped = link.set(0, 0)
            check(frames == dropped == 20, "stats of the partition: all 20 frames dropped (%d, %d)" % (frames, dropped))
            echoed = link.exchange(20, 2)
            check(len(echoed) == 20, "the partition over: all 20 come back again (%d)" % len(echoed))
        finally:
            link.close()
    print("link_emulator_test: PASS in %.1f s" % (time.monotonic() - started))


if __name__ == "__main__":
    main()
