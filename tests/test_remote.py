"""`kb.remote.RemoteKnowledgeBase`: the same answers as in-process, one kept-alive connection
opened again when the service closed it, and exit 4 (never a hang) against a closed port and
against a service that accepts connections but never answers."""

import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from conftest import ONTOPLAN, free_port
from kb.errors import BadInput, FormulaError, ServiceUnavailable
from kb.local import LocalKnowledgeBase
from kb.paths import SCENES
from kb.remote import RemoteKnowledgeBase
from kb.scene_files import load_scene


class SilentServer:
    """A TCP listener that accepts connections, reads what comes and never says a word; `closed`
    is set when a client has given up and closed its connection."""

    def __init__(self):
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(8)
        self.url = f"http://127.0.0.1:{self.listener.getsockname()[1]}"
        self.closed = threading.Event()
        self.accepted = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                conn = self.listener.accept()[0]
            except OSError:  # the listener was closed
                return
            self.accepted.append(conn)
            threading.Thread(target=self._read, args=(conn,), daemon=True).start()

    def _read(self, conn):
        try:
            while conn.recv(65536):
                pass
        except OSError:
            pass
        self.closed.set()  # the client's end closed: recv gave b""

    def close(self):
        self.listener.close()
        for conn in self.accepted:
            conn.close()


@pytest.fixture
def silent_server():
    server = SilentServer()
    yield server
    server.close()


def test_remote_answers_as_in_process(server):
    scene = load_scene(SCENES / "scenario-b.yaml")
    remote, local = RemoteKnowledgeBase(server.url, token=server.token), LocalKnowledgeBase()
    rid, lid = remote.load(scene), local.load(scene)
    assert remote.load(scene) == rid  # stored already: no second write
    start = {"robot": list(scene.robot.start)}
    assert remote.evaluate(rid) == local.evaluate(lid)
    assert remote.inference(rid, start) == local.inference(lid, start)
    body = scene.movable_bodies[0].name
    assert remote.validity(rid, start, [body]) == local.validity(lid, start, [body])
    checks = [(start, [body]), ({"robot": [3.0, 3.45, 0.0]}, [body])]  # far away; below box-1
    assert remote.validity_batch(rid, checks) == local.validity_batch(lid, checks)
    with pytest.raises(FormulaError) as err:
        remote.evaluate(rid, "F (")
    assert err.value.position is not None
    assert remote.constants() == local.constants() == {"contact_slop": 0.005, "contact_wedge": 0.01,
                                                        "mregion_depth_radii": 2.0}


@pytest.fixture
def forgetful_server():
    """An HTTP/1.1 service that answers each connection's first request with keep-alive, then
    closes the connection without a word: what a service restarting between two questions
    looks like to a client. Yields its URL and the number of connections it accepted."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(8)
    accepted = []

    def serve():
        while True:
            try:
                conn, _ = listener.accept()
            except OSError:
                return
            accepted.append(conn)
            with conn:
                request = b""
                while b"\r\n\r\n" not in request:
                    request += conn.recv(65536)
                body = b'{"status": "ok"}'
                conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\n"
                             b"Content-Length: %d\r\n\r\n%s" % (len(body), body))

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{listener.getsockname()[1]}", accepted
    listener.close()


def test_a_connection_the_service_closed_is_opened_again(forgetful_server):
    url, accepted = forgetful_server
    remote = RemoteKnowledgeBase(url, timeout=2)
    answers = [remote._request("GET", "/health") for _ in range(3)]
    assert answers == [{"status": "ok"}] * 3
    assert len(accepted) == 3


def test_every_connection_sets_tcp_nodelay(forgetful_server):
    """http.client sends a request's head and body apart: without TCP_NODELAY the body would wait
    for the service's delayed ACK of the head (Nagle's algorithm). What is checked is that the
    option is set on every connection the client opens, the first and those opened again."""
    url, accepted = forgetful_server
    remote = RemoteKnowledgeBase(url, timeout=2)
    sockets = []
    for _ in range(2):
        remote._request("GET", "/health")
        sockets.append(remote._connection.sock)
        assert remote._connection.sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY)
    assert len(accepted) == 2 and sockets[0] is not sockets[1]  # the second one is a new connection


def test_not_an_http_url_is_bad_input():
    with pytest.raises(BadInput, match="http"):
        RemoteKnowledgeBase("localhost:8000")


def test_closed_port_raises_service_unavailable():
    url = f"http://127.0.0.1:{free_port()}"
    with pytest.raises(ServiceUnavailable) as err:
        RemoteKnowledgeBase(url, timeout=2).evaluate("scenario-a")
    assert str(err.value).startswith(f"the knowledge service at {url} cannot be reached (")
    assert "ConnectionRefusedError" in str(err.value)


def test_silent_service_times_out(silent_server):
    """The client waits its read timeout, no more: it gives up naming the timeout, and closes
    its connection (the service sees it go)."""
    with pytest.raises(ServiceUnavailable) as err:
        RemoteKnowledgeBase(silent_server.url, timeout=0.5).evaluate("scenario-a")
    assert str(err.value) == (f"the knowledge service at {silent_server.url} did not answer "
                              "POST /v1/evaluate within 0.5 s")
    assert silent_server.closed.wait(10)


@pytest.mark.parametrize("service", ["closed", "silent"])
def test_plan_with_an_unreachable_service_exits_4(service, silent_server, tmp_path):
    url = silent_server.url if service == "silent" else f"http://127.0.0.1:{free_port()}"
    done = subprocess.run(
        [str(ONTOPLAN), "plan", str(SCENES / "scenario-a.yaml"), "--kb-url", url, "--json",
         "--out", str(tmp_path)], capture_output=True, text=True, timeout=60,
        env={"ONTOPLAN_KB_TIMEOUT": "1", "PATH": str(Path(sys.executable).parent)})
    assert done.returncode == 4, done.stderr
    assert url in done.stderr


def test_plan_with_a_url_that_is_not_http_exits_3(tmp_path):
    out = tmp_path / "out"
    done = subprocess.run(
        [str(ONTOPLAN), "plan", str(SCENES / "scenario-b.yaml"), "--kb-url", "localhost:8000",
         "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 3, done.stderr
    assert "--kb-url" in done.stderr and "localhost:8000" in done.stderr
    assert not out.exists()
