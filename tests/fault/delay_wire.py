#!/usr/bin/python3
"""A delaying Ethernet wire between network namespaces, for kernels without sch_netem.

Each --link NS_A:IF_A:NS_B:IF_B becomes two TAP devices: IF_A inside namespace NS_A and IF_B inside
NS_B (e.g. a host's fg0 and a bridge port). This process holds both TAPs and copies every Ethernet
frame read from one into the other. While the impairment is on, a frame is written DELAY ms after it
was read (plus a uniform jitter in [-JITTER, +JITTER] ms), in both directions; while it is off, at
once. A direction never reorders: a frame never leaves before the one read ahead of it, so jitter
and switching the impairment off never reorder a stream (TCP and RTPS see a plain slow link).

Run time control by signal: SIGUSR1 switches the impairment on, SIGUSR2 off; SIGTERM, SIGINT or
SIGHUP stop the wire. It also stops by itself when its parent process is gone. The TAPs exist only
while this process holds them: when it stops, the links vanish (a wire out of the path is no link).

The queue is bounded (--queue-limit frames over all directions): a frame beyond it is dropped and
counted. At exit it prints one line per direction and a totals line, key=value, e.g.
  delay_wire totals: read=812 forwarded=809 delayed=400 dropped_queue=0 write_failed=3 \
held_min_ms=20.03 held_max_ms=21.40
where delayed counts frames written while held for the impairment, held_* their time in the wire
(read to write), and write_failed frames the kernel refused (e.g. the TAP was set down).

Only the standard library (Debian's python3): TAPs through /dev/net/tun, namespaces through
libc's setns (Python 3.11 has no os.setns), one epoll loop. Needs CAP_NET_ADMIN.
"""

import argparse
import collections
import ctypes
import fcntl
import os
import random
import select
import signal
import struct
import sys
import time

CLONE_NEWNET = 0x40000000
TUNSETIFF = 0x400454CA
IFF_TAP = 0x0002
IFF_NO_PI = 0x1000
PR_SET_PDEATHSIG = 1
IFNAMSIZ = 16
MAX_FRAME = 65536
# Frames read from one TAP per wake-up, so one busy direction cannot starve the others' timers.
READ_BURST = 64
# Longest sleep of the loop, so a parent that is gone is noticed soon after.
IDLE_WAKE_S = 0.25

libc = ctypes.CDLL(None, use_errno=True)


class Stop(Exception):
    """Raised from the stop signals' handler to leave the loop and print the counters."""


def enter_netns(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        if libc.setns(fd, CLONE_NEWNET) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"setns({path}): {os.strerror(err)}")
    finally:
        os.close(fd)


def open_tap(netns_path, ifname):
    """A TAP device IFNAME in the namespace at NETNS_PATH; returns its non-blocking fd.

    A TAP is made in the namespace of the process that opens /dev/net/tun, so we enter the
    namespace for the open and return to our own afterwards (the caller does)."""
    enter_netns(netns_path)
    fd = os.open("/dev/net/tun", os.O_RDWR | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        fcntl.ioctl(fd, TUNSETIFF, struct.pack("16sH22x", ifname.encode(), IFF_TAP | IFF_NO_PI))
    except OSError as e:
        os.close(fd)
        raise OSError(e.errno, f"TAP {ifname} in {netns_path}: {e.strerror}") from None
    return fd


class Direction:
    """One way of one link: frames read from `src` wait in `queue` to be written to `dst`."""

    def __init__(self, name, src, dst):
        self.name = name
        self.src = src
        self.dst = dst
        self.queue = collections.deque()  # (release_time_s, read_time_s, delayed, frame), FIFO
        self.last_release_s = 0.0
        self.read = self.forwarded = self.delayed = 0
        self.dropped_queue = self.write_failed = 0
        self.held_min_s = float("inf")
        self.held_max_s = 0.0

    def counters(self):
        return {
            "read": self.read,
            "forwarded": self.forwarded,
            "delayed": self.delayed,
            "dropped_queue": self.dropped_queue,
            "write_failed": self.write_failed,
        }


class Wire:
    def __init__(self, directions, delay_s, jitter_s, queue_limit):
        self.directions = directions
        self.delay_s = delay_s
        self.jitter_s = jitter_s
        self.queue_limit = queue_limit
        self.queued = 0
        self.impaired = False
        self.parent = os.getppid()

    def set_impaired(self, on):
        self.impaired = on
        state = f"on ({self.delay_s * 1e3:g} ms +- {self.jitter_s * 1e3:g} ms each way)" if on else "off"
        print(f"delay_wire: impairment {state}", file=sys.stderr, flush=True)

    def take(self, d, now):
        """Reads what d's source has (up to READ_BURST frames) into d's queue."""
        for _ in range(READ_BURST):
            try:
                frame = os.read(d.src, MAX_FRAME)
            except BlockingIOError:
                return
            except OSError:
                return  # e.g. the TAP is down: nothing to read
            d.read += 1
            if self.queued >= self.queue_limit:
                d.dropped_queue += 1
                continue
            release_s = now
            if self.impaired:
                release_s += self.delay_s + random.uniform(-self.jitter_s, self.jitter_s)
            # Never ahead of the frame before it: FIFO per direction.
            release_s = max(release_s, d.last_release_s)
            d.last_release_s = release_s
            d.queue.append((release_s, now, self.impaired, frame))
            self.queued += 1

    def release(self, d, now):
        """Writes d's frames that are due."""
        while d.queue and d.queue[0][0] <= now:
            _, read_s, delayed, frame = d.queue.popleft()
            self.queued -= 1
            try:
                os.write(d.dst, frame)
            except OSError:
                d.write_failed += 1  # the TAP is down (link cut) or the kernel is full: a lost frame
                continue
            d.forwarded += 1
            if delayed:
                d.delayed += 1
                held_s = time.monotonic() - read_s
                d.held_min_s = min(d.held_min_s, held_s)
                d.held_max_s = max(d.held_max_s, held_s)

    def run(self):
        poller = select.epoll()
        by_fd = {}
        for d in self.directions:
            by_fd[d.src] = d
            poller.register(d.src, select.EPOLLIN)
        while True:
            if os.getppid() != self.parent:
                print("delay_wire: parent gone, stopping", file=sys.stderr, flush=True)
                return
            now = time.monotonic()
            due = [d.queue[0][0] for d in self.directions if d.queue]
            timeout_s = IDLE_WAKE_S if not due else min(IDLE_WAKE_S, max(0.0, min(due) - now))
            # epoll rounds the timeout up to whole milliseconds: a frame is late by < 1 ms, never early.
            for fd, _ in poller.poll(timeout_s):
                self.take(by_fd[fd], time.monotonic())
            now = time.monotonic()
            for d in self.directions:
                self.release(d, now)

    def report(self):
        totals = collections.Counter()
        held_min_s, held_max_s = float("inf"), 0.0
        for d in self.directions:
            c = d.counters()
            totals.update(c)
            held_min_s, held_max_s = min(held_min_s, d.held_min_s), max(held_max_s, d.held_max_s)
            print(f"delay_wire {d.name}: " + " ".join(f"{k}={v}" for k, v in c.items()), flush=True)
        held = ""
        if totals["delayed"]:
            held = f" held_min_ms={held_min_s * 1e3:.2f} held_max_ms={held_max_s * 1e3:.2f}"
        keys = ("read", "forwarded", "delayed", "dropped_queue", "write_failed")
        print("delay_wire totals: " + " ".join(f"{k}={totals[k]}" for k in keys) + held, flush=True)


def parse_link(text):
    parts = text.split(":")
    if len(parts) != 4 or not all(parts):
        raise argparse.ArgumentTypeError(f"bad --link {text!r}: want NETNS_A:IFNAME_A:NETNS_B:IFNAME_B")
    for ifname in (parts[1], parts[3]):
        if len(ifname) >= IFNAMSIZ or "/" in ifname:
            raise argparse.ArgumentTypeError(f"bad interface name {ifname!r}: at most 15 characters, no '/'")
    netns = [p if "/" in p else f"/run/netns/{p}" for p in (parts[0], parts[2])]
    for path in netns:
        if not os.path.exists(path):
            raise argparse.ArgumentTypeError(f"no network namespace at {path}")
    return (netns[0], parts[1], netns[1], parts[3])


def bounded(kind, low, high, unit=""):
    """An argparse type: a `kind` (float or int) within [low, high]."""

    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {'a number' if kind is float else 'an integer'}: {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text}{unit}: want {low} to {high}")
        return value

    return parse


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--link", type=parse_link, action="append", required=True,
                        metavar="NETNS_A:IFNAME_A:NETNS_B:IFNAME_B",
                        help="a wire between a new TAP IFNAME_A in NETNS_A and a new TAP IFNAME_B in "
                             "NETNS_B (a name under /run/netns or a path); repeatable")
    parser.add_argument("--delay-ms", type=bounded(float, 0, 10000, " ms"), default=20.0,
                        help="delay each way while impaired (default 20)")
    parser.add_argument("--jitter-ms", type=bounded(float, 0, 10000, " ms"), default=0.0,
                        help="uniform jitter around the delay, at most the delay (default 0)")
    parser.add_argument("--queue-limit", type=bounded(int, 1, 1_000_000), default=4096,
                        help="frames held at most over all directions; more are dropped (default 4096)")
    parser.add_argument("--impaired", action="store_true", help="start with the impairment on")
    parser.add_argument("--ready-file", help="created once every TAP exists")
    args = parser.parse_args()
    if args.jitter_ms > args.delay_ms:
        parser.error(f"--jitter-ms {args.jitter_ms:g} exceeds --delay-ms {args.delay_ms:g}")

    # Stop with the parent even if it dies by SIGKILL (and check getppid in the loop, for the race
    # where it died before this call).
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    home = os.open("/proc/self/ns/net", os.O_RDONLY)
    directions = []
    try:
        for ns_a, if_a, ns_b, if_b in args.link:
            fd_a = open_tap(ns_a, if_a)
            fd_b = open_tap(ns_b, if_b)
            a, b = os.path.basename(ns_a), os.path.basename(ns_b)
            directions.append(Direction(f"{a}/{if_a}->{b}/{if_b}", fd_a, fd_b))
            directions.append(Direction(f"{b}/{if_b}->{a}/{if_a}", fd_b, fd_a))
    except OSError as e:
        print(f"delay_wire: {e}", file=sys.stderr)
        return 1
    finally:
        if libc.setns(home, CLONE_NEWNET) != 0:
            print("delay_wire: cannot return to its own network namespace", file=sys.stderr)
        os.close(home)

    wire = Wire(directions, args.delay_ms / 1e3, args.jitter_ms / 1e3, args.queue_limit)

    def stop(signum, _frame):
        raise Stop(signal.Signals(signum).name)

    for s in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(s, stop)
    signal.signal(signal.SIGUSR1, lambda *_: wire.set_impaired(True))
    signal.signal(signal.SIGUSR2, lambda *_: wire.set_impaired(False))
    if args.impaired:
        wire.set_impaired(True)
    if args.ready_file:
        with open(args.ready_file, "w") as f:
            f.write(f"{os.getpid()}\n")
    print(f"delay_wire: {len(args.link)} links up", file=sys.stderr, flush=True)
    try:
        wire.run()
    except Stop as s:
        print(f"delay_wire: stopped by {s}", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        pass
    wire.report()
    return 0


if __name__ == "__main__":
    sys.exit(main())
