"""`ontoplan serve`: the knowledge service over HTTP/JSON (docs/CONTRACT.md, section 4), served by waitress.

Binds 127.0.0.1 unless told otherwise. Requests that change stored knowledge need the bearer
token from `$ONTOPLAN_API_TOKEN` or `--token-file`; without one they are refused.
"""

from __future__ import annotations

import errno
import signal
import sys
import threading

from kb.errors import BadInput, LimitExceeded
from ontoplan.commands import check_out_dir

#: Errors of binding that are the port's fault (taken, or privileged), not the host's.
_PORT_ERRORS = (errno.EADDRINUSE, errno.EACCES)
#: Connections held open at once: beyond them, a new connection closes the one that has waited
#: longest for its request to arrive (slow clients cannot keep /health from answering).
MAX_CONNECTIONS = 100
#: The most worker threads, plan processes and waiting plan jobs a service may be started with.
MAX_THREADS = 1024
MAX_PLAN_WORKERS = 256
MAX_PLAN_QUEUE = 10_000


def register(subparsers):
    cmd = subparsers.add_parser("serve", help="run the knowledge service (HTTP/JSON)", description=__doc__)
    cmd.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    cmd.add_argument("--port", type=int, default=8000, help="port (default 8000; 0 picks a free one)")
    cmd.add_argument("--data-dir", default=None, metavar="DIR",
                     help="where scenes, plan jobs and their outputs are kept "
                          "(default $XDG_DATA_HOME/ontoplan)")
    cmd.add_argument("--token-file", default=None, metavar="F",
                     help="file holding the API token (default: $ONTOPLAN_API_TOKEN)")
    cmd.add_argument("--threads", type=int, default=8, help="waitress worker threads (default 8)")
    cmd.add_argument("--plan-workers", type=int, default=1, help="plan jobs running at once (default 1)")
    cmd.add_argument("--plan-queue", type=int, default=4, help="plan jobs waiting at most (default 4)")
    cmd.add_argument("--dask-scheduler", default=None, metavar="ADDRESS",
                     help="run plan jobs on the Dask cluster of this scheduler (tcp://host:8786), "
                          "whose workers (`dask worker ADDRESS`) ask this service for knowledge; "
                          "--plan-workers then does not apply (default: a local process pool)")
    cmd.add_argument("--public-url", default=None, metavar="URL",
                     help="where the Dask workers reach this service (default: http://HOST:PORT as "
                          "bound, the machine's name when bound to all addresses)")
    cmd.add_argument("--time-limit", type=float, default=10.0, metavar="S",
                     help="seconds the reasoning of one request may take (default 10)")
    cmd.add_argument("--heavy-requests", type=int, default=None, metavar="N",
                     help="expensive requests (large bodies, scenes to load, queries) from clients "
                          "without the token answered at once (default: a quarter of --threads)")
    cmd.set_defaults(run=run)
    return cmd


def run(args):
    from waitress.server import create_server

    from api.app import MAX_BODY, create_app
    from api.auth import load_token
    from api.extensions import get_knowledge
    from api.store import default_data_dir

    if not 0 <= args.port <= 65535:
        raise BadInput(f"expected a port in 0..65535, got {args.port}", "--port")
    heavy = args.heavy_requests if args.heavy_requests is not None else max(1, args.threads // 4)
    for option, value, least, most in (("--threads", args.threads, 1, MAX_THREADS),
                                       ("--plan-workers", args.plan_workers, 1, MAX_PLAN_WORKERS),
                                       ("--plan-queue", args.plan_queue, 0, MAX_PLAN_QUEUE),
                                       ("--heavy-requests", heavy, 1, MAX_THREADS)):
        if value < least:
            raise BadInput(f"must be >= {least}, got {value}", option)
        if value > most:  # each a thread or a process started (or a job kept) before it is needed
            raise LimitExceeded(f"{value}, more than the {most} allowed", option, limit=most)
    if heavy >= args.threads:
        raise BadInput(f"must be fewer than --threads ({args.threads}), so that small requests "
                       f"always find a worker; got {heavy}", "--heavy-requests")
    if not 0 < args.time_limit <= 3600:
        raise BadInput(f"expected seconds in (0, 3600], got {args.time_limit}", "--time-limit")
    try:
        token = load_token(args.token_file)
    except (OSError, ValueError) as exc:
        raise BadInput(f"cannot read the token: {exc}", "--token-file") from None
    # the GIL changes hands every millisecond instead of every 5: a small question waits less
    # behind threads busy in Python (validating a large scene) before it gets its turn
    sys.setswitchinterval(0.001)
    data_dir = args.data_dir or str(default_data_dir())
    check_out_dir(data_dir, "--data-dir")
    if args.public_url is not None:
        _check_url(args.public_url, "--public-url")
    try:
        app = create_app({"DATA_DIR": data_dir, "API_TOKEN": token,
                          "PLAN_WORKERS": args.plan_workers, "PLAN_QUEUE": args.plan_queue,
                          "DASK_SCHEDULER": args.dask_scheduler, "PUBLIC_URL": args.public_url,
                          "REASONING_TIME_LIMIT": args.time_limit, "HEAVY_REQUESTS": heavy})
    except OSError as exc:  # the data directory's folders cannot be made
        raise BadInput(f"cannot use {data_dir!r} for the data: {exc.strerror or exc}", "--data-dir") from None
    # waitress refuses a body over MAX_BODY from its Content-Length, before reading any of it (it
    # refuses max_request_body_size bytes and more); its connection_limit is never reached, the
    # channels shedding the longest waiting one beyond MAX_CONNECTIONS (_answer_as_the_service)
    try:
        server = create_server(app, host=args.host, port=args.port, threads=args.threads,
                               max_request_body_size=MAX_BODY + 1, connection_limit=MAX_CONNECTIONS + 16,
                               ident="ontoplan")
    except (OSError, ValueError) as exc:  # an address that does not resolve, a port in use
        reason = getattr(exc, "strerror", None) or str(exc)
        raise BadInput(f"cannot listen on {args.host!r} port {args.port}: {reason}",
                       "--port" if isinstance(exc, OSError) and exc.errno in _PORT_ERRORS
                       else "--host") from None
    _answer_as_the_service(server)
    # the rule base and the query rules load beside the first requests, not within them
    with app.app_context():
        threading.Thread(target=get_knowledge().warm_up, name="warm-up", daemon=True).start()
    host, port = server.socket.getsockname()[:2]
    jobs = app.extensions["ontoplan.jobs"]
    if args.public_url is None:
        jobs.serve_at(_own_url(host, port))
    on_dask = f"; plan jobs on Dask at {args.dask_scheduler}, its workers asking {jobs.service_url}" \
        if args.dask_scheduler else ""
    print(f"ontoplan serve: http://{host}:{port}/ (data in {data_dir}; "
          f"{'writes need the token' if token else 'no API token: writes are refused'}{on_dask})",
          file=sys.stderr, flush=True)
    # SIGTERM ends the server like Ctrl-C, so that plan processes are stopped on the way out
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt))
    try:
        server.run()
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
        jobs.close()
    return {"stopped": True, "url": f"http://{host}:{port}/"}, 0


def _check_url(url: str, option: str) -> None:
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(url)
        parts.port  # noqa: B018 - refuses a port that is not a number or past 65535
    except ValueError as exc:
        raise BadInput(f"expected an http:// or https:// URL, got {url!r} ({exc})", option) from None
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise BadInput(f"expected an http:// or https:// URL, got {url!r}", option)


def _own_url(host: str, port: int) -> str:
    """The service's URL for its Dask workers: the bound address, or the machine's name when it
    is bound to every address (which no worker can connect to)."""
    import ipaddress
    import socket

    if ipaddress.ip_address(host).is_unspecified:
        host = socket.getfqdn()
    elif ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}"


def _answer_as_the_service(server) -> None:
    """Make waitress's channels (one per connection) behave as the service must:

    - what waitress cannot read itself (a bad request line or chunk, headers over its limit, a
      body over max_request_body_size, a bad Content-Length) it answers before the app sees it,
      in text/plain; these are answered as application/problem+json like every other error of
      the service (docs/CONTRACT.md, section 4);
    - waitress stops accepting connections once connection_limit are open, so a hundred clients
      that send a header line every few seconds kept everyone else out, /health too. Here a
      new connection, once MAX_CONNECTIONS are open, closes the one that has waited longest for
      its request (a request still arriving, or an idle connection between requests); one
      whose request is being answered is never closed."""
    import json
    import time

    from waitress.channel import HTTPChannel
    from waitress.server import BaseWSGIServer
    from waitress.task import ErrorTask

    from api.app import DEFENSIVE_HEADERS, MAX_BODY
    from api.problems import PROBLEM_MIME, Problem

    kinds = {400: "bad-request", 413: "body-too-large", 431: "header-fields-too-large"}

    class ProblemErrorTask(ErrorTask):
        def execute(self):
            error = self.request.error
            detail = (f"the body is over {MAX_BODY} bytes, the most a request may send"
                      if error.code == 413 else str(error.body))
            problem = Problem(error.code, kinds.get(error.code, "http-error"), detail, title=error.reason)
            body = json.dumps(problem.body()).encode("utf-8")
            self.status = f"{error.code} {error.reason}"
            self.response_headers.append(("Content-Type", PROBLEM_MIME))
            self.response_headers.extend(DEFENSIVE_HEADERS.items())
            self.set_close_on_finish()
            self.content_length = len(body)
            self.write(body)

    class ServiceChannel(HTTPChannel):
        error_task_class = ProblemErrorTask

        def __init__(self, server, sock, addr, adj, map=None):
            super().__init__(server, sock, addr, adj, map=map)
            # when the request it waits for began to arrive (while idle: when the last one did,
            # or when the connection was opened)
            self.waiting_since = self.creation_time
            self._shed_one_waiting()

        def received(self, data):
            if self.request is None and not self.requests:
                self.waiting_since = time.time()
            return super().received(data)

        def _shed_one_waiting(self) -> None:
            channels = [c for c in self._map.values() if isinstance(c, HTTPChannel) and c is not self]
            if len(channels) < MAX_CONNECTIONS:
                return
            waiting = [c for c in channels if not c.requests]  # none of its requests is being answered
            if waiting:
                min(waiting, key=lambda c: c.waiting_since).handle_close()

    for listener in (server, *getattr(server, "map", {}).values()):
        if isinstance(listener, BaseWSGIServer):
            listener.channel_class = ServiceChannel
