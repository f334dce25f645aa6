#!/usr/bin/env python3
"""scripts/lib/link_emulator.py: a network link with delay and loss, in user space, for kernels without sch_netem.

What it emulates: a cable between two ends. Every frame (or datagram) that comes in on one end goes out on the
other DELAY ms later, unless it is dropped, with probability LOSS %, as `tc qdisc ... netem delay DELAY loss LOSS`
on both ends of a veth pair would. Each direction is delayed on its own; the order of frames is kept. A LOSS of 100
is a partition (nothing gets through, as with the link down); back to less, frames flow again (those dropped are
lost, as on a real cable).

    link_emulator.py CONTROL tap DEVICE_A DEVICE_B   two TAP devices it creates (scripts/cluster-test: node3's cable,
                                                     one end moved into node3's namespace, the other on the bridge)
    link_emulator.py CONTROL udp LISTEN_PORT TARGET_PORT
                                                     UDP on loopback only: datagrams sent to 127.0.0.1:LISTEN_PORT go
                                                     to 127.0.0.1:TARGET_PORT, the answers back to the last sender
                                                     (tests/scripts/link_emulator_test.py)

CONTROL is a file holding "DELAY LOSS" (ms and %), read at the start and on each SIGHUP. On each of these it also
writes "FRAMES DROPPED", the frames that came in and those dropped since the previous one, to CONTROL.stats
(replaced at once, so a reader never sees half of it), after applying the new values: once CONTROL.stats is new,
so is the link. It prints "ready" on stdout once both ends are open and SIGHUP is handled. It runs until killed.
"""

import collections
import fcntl
import os
import random
import select
import signal
import socket
import struct
import sys
import time

TUNSETIFF, IFF_TAP, IFF_NO_PI = 0x400454CA, 0x0002, 0x1000
LOOPBACK = "127.0.0.1"


class TapEnd:
    """A TAP device: whole Ethernet frames, as a cable carries them."""

    def __init__(self, name):
        self.fd = os.open("/dev/net/tun", os.O_RDWR | os.O_NONBLOCK)
        fcntl.ioctl(self.fd, TUNSETIFF, struct.pack("16sH", name.encode(), IFF_TAP | IFF_NO_PI))

    def fileno(self):
        return self.fd

    def read(self):
        return os.read(self.fd, 65536)

    def write(self, frame):
        os.write(self.fd, frame)


class UdpEnd:
    """A UDP socket on loopback: sends to PEER, or (PEER None) to whoever sent to it last."""

    def __init__(self, port, peer=None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((LOOPBACK, port))
        self.sock.setblocking(False)
        self.peer, self.learns = peer, peer is None

    def fileno(self):
        return self.sock.fileno()

    def read(self):
        data, sender = self.sock.recvfrom(65536)
        if self.learns:
            self.peer = sender
        return data

    def write(self, frame):
        if self.peer is not None:
            self.sock.sendto(frame, self.peer)


def usage():
    sys.exit("usage: link_emulator.py CONTROL tap DEVICE_A DEVICE_B | CONTROL udp LISTEN_PORT TARGET_PORT")


def main(argv):
    if len(argv) != 4 or argv[1] not in ("tap", "udp"):
        usage()
    control = argv[0]
    if argv[1] == "tap":
        ends = [TapEnd(argv[2]), TapEnd(argv[3])]
    else:
        ends = [UdpEnd(int(argv[2])), UdpEnd(0, (LOOPBACK, int(argv[3])))]
    link = {"delay": 0.0, "loss": 0.0, "frames": 0, "dropped": 0}

    def reload(*_):
        with open(control) as f:
            delay_ms, loss_pct = f.read().split()[:2]
        link["delay"], link["loss"] = float(delay_ms) / 1000, float(loss_pct) / 100
        with open(control + ".stats.tmp", "w") as f:
            f.write("%d %d\n" % (link["frames"], link["dropped"]))
        os.replace(control + ".stats.tmp", control + ".stats")
        link["frames"] = link["dropped"] = 0

    signal.signal(signal.SIGHUP, reload)
    reload()
    print("ready", flush=True)
    queues = [collections.deque(), collections.deque()]  # frames read from ends[i], due on ends[1 - i]
    while True:
        now = time.monotonic()
        for i, queue in enumerate(queues):
            while queue and queue[0][0] <= now:
                try:
                    ends[1 - i].write(queue.popleft()[1])
                except OSError:
                    pass  # the device's queue is full (or no one listens): the frame is lost, as on a real link
        due = [q[0][0] for q in queues if q]
        readable = select.select(ends, [], [], max(0.0, min(due) - now) if due else 1.0)[0]
        for i, end in enumerate(ends):
            while end in readable:
                try:
                    frame = end.read()
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    break  # e.g. ECONNREFUSED reported on a UDP socket: nothing to read
                link["frames"] += 1
                if random.random() < link["loss"]:
                    link["dropped"] += 1
                else:
                    queues[i].append((time.monotonic() + link["delay"], frame))


if __name__ == "__main__":
    main(sys.argv[1:])
