"""framegraph for Python: frame-graph lookups over DDS, and rotations over numpy arrays.

Local, with no DDS (docs/python.md):
  framegraph.execute(request) / framegraph.batch(requests) answer the batch JSON contract
  (docs/batch.md) as dicts, exactly as `framegraph batch --local` answers the same lines;
  framegraph.Graph() keeps a frame graph between calls;
  framegraph.convert / compose / inverse / apply / slerp / angle / mean work on numpy arrays.

Over DDS: framegraph.Client(domain) talks to framegraphd (lookup, can_transform,
wait_for_transform, transform_points, set, frames, execute, batch, pose streams, broadcasters).

Errors are exceptions carrying the contract's codes: framegraph.Error and its subclasses
LookupError, ConnectivityError, ExtrapolationError, InvalidArgumentError, TimeoutError, ParseError
(each with .code, .message and .detail).
"""

import asyncio as _asyncio
import json as _json

import numpy as _np

from ._framegraph import (  # noqa: F401  (re-exported)
    Broadcaster,
    ConnectivityError,
    Error,
    ExtrapolationError,
    InvalidArgumentError,
    LookupError,
    ParseError,
    PoseSubscription,
    TimeoutError,
    Transform,
    _Client,
    _LocalGraph,
    angle,
    apply,
    compose,
    convert,
    inverse,
    mean,
    slerp,
)

__all__ = [
    "Broadcaster", "Client", "ConnectivityError", "Error", "ExtrapolationError", "Graph",
    "InvalidArgumentError", "LookupError", "ParseError", "PoseSubscription", "TimeoutError",
    "Transform", "angle", "apply", "batch", "compose", "convert", "execute", "inverse", "mean",
    "slerp",
]

_ERROR_CLASSES = {
    "LOOKUP": LookupError,
    "CONNECTIVITY": ConnectivityError,
    "EXTRAPOLATION": ExtrapolationError,
    "INVALID_ARGUMENT": InvalidArgumentError,
    "TIMEOUT": TimeoutError,
    "PARSE": ParseError,
}


def _error(code, message, detail=None):
    """The exception of a contract error (code, message, detail)."""
    exc = _ERROR_CLASSES.get(code, Error)(message)
    exc.code = code
    exc.message = message
    exc.detail = detail if code == "EXTRAPOLATION" else None
    return exc


def _json_default(value):
    # numpy values inside a request dict: arrays become lists, scalars numbers.
    if isinstance(value, _np.ndarray):
        return value.tolist()
    if isinstance(value, _np.generic):
        return value.item()
    raise TypeError(f"framegraph: a request holds a {type(value).__name__}, which JSON cannot carry")


def _line(request):
    if isinstance(request, str):  # already a JSON line
        return request
    # Python's float repr is the shortest text that reads back to the same double, and the
    # contract's parser reads it so: a request's numbers reach core::Execute bit for bit. NaN and
    # infinities are written as JSON cannot hold them, so they get the contract's PARSE reply, as
    # they would from a file.
    return _json.dumps(request, default=_json_default, allow_nan=True, separators=(",", ":"))


def _replies(lines):
    return [_json.loads(line) for line in lines]


class Graph:
    """A frame graph in this process (no DDS), like the one `framegraph batch --local` keeps.

    cache_time: seconds of dynamic history kept per frame (tf2's default, 10).
    """

    def __init__(self, cache_time=10.0):
        self._graph = _LocalGraph(float(cache_time))

    def execute(self, request):
        """One request dict of the batch contract (docs/batch.md); returns the reply dict.
        A str is taken as a JSON line as it is."""
        return _json.loads(self._graph.execute_line(_line(request)))

    def batch(self, requests):
        """Requests in order; returns one reply dict each."""
        return _replies(self._graph.execute_lines([_line(r) for r in requests]))

    def set(self, parent, child, translation=(0.0, 0.0, 0.0), quaternion=(1.0, 0.0, 0.0, 0.0), stamp=None,
            static=False):
        """Inserts X_parent_child; quaternion is (w, x, y, z), normalised if not unit."""
        self._graph.set(parent, child, translation, quaternion, stamp, static)

    def lookup(self, target, source, time=None):
        """X_target_source (a Transform) at `time` (None or 0: the latest common time)."""
        return self._graph.lookup(target, source, time)

    def can_transform(self, target, source, time=None):
        return self._graph.can_transform(target, source, time)

    def transform_points(self, target, source, points, time=None):
        """p_target = X_target_source · p_source for each row of an (N, 3) array."""
        return self.lookup(target, source, time).transform_points(_np.asarray(points, dtype=float))


def execute(request, *, cache_time=10.0):
    """Answers one request of the batch contract on a fresh local graph: what
    `echo LINE | framegraph batch --local` prints, as a dict."""
    return Graph(cache_time).execute(request)


def batch(requests, *, cache_time=10.0):
    """Answers the requests in order on one fresh local graph: what `framegraph batch --local`
    prints for those lines, as dicts."""
    return Graph(cache_time).batch(requests)


class Client(_Client):
    """A client of framegraphd over DDS.

    Client(domain=0, config=None, timeout=2.0): config is a Cyclone XML file (None: CYCLONEDDS_URI
    if set, else framegraph's loopback default); timeout is the default of every call, in seconds;
    spin_us is how long a waiting call spins before it sleeps (the C++ ClientOptions::spin).
    Every call releases the GIL while it waits; calls may come from any number of threads.
    Times are seconds since 1970; None or 0 means the latest.
    """

    def execute(self, request, timeout=None):
        """One request dict through the server: what `framegraph batch --domain N` prints for it."""
        return _json.loads(self.execute_line(_line(request), timeout))

    def batch(self, requests, timeout=None):
        """Requests in order, in one round trip; one reply dict each."""
        return _replies(self.execute_lines([_line(r) for r in requests], timeout))

    def transform_points(self, target, source, points, time=None, *, timeout=None):
        """p_target = X_target_source · p_source for each row of an (N, 3) array (one lookup)."""
        return self.lookup(target, source, time, timeout=timeout).transform_points(_np.asarray(points, dtype=float))

    def static_broadcaster(self, authority="static_broadcaster"):
        """A Broadcaster on framegraph/tf_static (kept set, republished to late joiners)."""
        return self.broadcaster(authority, True)

    # The same functions as framegraph.convert etc.: conversions are answered here, not by the
    # server, with the very code the server would run.
    convert = staticmethod(convert)

    async def lookup_async(self, target, source, time=None, *, timeout=None):
        """Awaitable lookup: no thread waits; the reply completes the future on the event loop."""
        return await self._awaited(lambda done: self._lookup_async(target, source, time, timeout, done))

    async def batch_async(self, requests, timeout=None):
        """Awaitable batch: the requests in order, in one round trip; one reply dict each, as batch()."""
        lines = [_line(r) for r in requests]
        return _replies(await self._awaited(lambda done: self._execute_lines_async(lines, timeout, done)))

    async def execute_async(self, request, timeout=None):
        """Awaitable execute: one request dict through the server, as execute()."""
        return (await self.batch_async([request], timeout))[0]

    async def _awaited(self, start):
        """Runs `start(done)`, whose `done(result, error)` comes once on a DDS thread holding the
        GIL, and awaits it on the running loop."""
        loop = _asyncio.get_running_loop()
        future = loop.create_future()

        def settle(result, error):
            if future.cancelled():
                return
            if error is None:
                future.set_result(result)
            else:
                future.set_exception(_error(*error))

        def done(result, error):  # on a DDS thread, holding the GIL
            loop.call_soon_threadsafe(settle, result, error)

        start(done)
        return await future
