"""The real service for the tests: the binary the repository built (or
`IMPLICIT_GOALS_BINARY`), on a free port with a fresh database and an
operator's token."""

import os
import socket
import subprocess
import tempfile
import time
import urllib.request

import pytest

from implicit_goals import Client

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
BINARY = os.environ.get("IMPLICIT_GOALS_BINARY", os.path.join(ROOT, "target", "debug", "implicit-goals"))
TOKEN = "python-client-token"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def base_url():
    port = free_port()
    with tempfile.TemporaryDirectory() as directory:
        database = os.path.join(directory, "client.db")
        server = subprocess.Popen(
            [BINARY, "serve", "--addr", f"127.0.0.1:{port}", "--database", database, "--api-token", TOKEN],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        base = f"http://127.0.0.1:{port}"
        try:
            for _ in range(400):
                try:
                    urllib.request.urlopen(f"{base}/readyz")
                    break
                except OSError:
                    time.sleep(0.05)
            yield base
        finally:
            server.terminate()
            server.wait(timeout=10)


@pytest.fixture
def client(base_url):
    return Client(base_url, token=TOKEN)


@pytest.fixture
def example():
    """`robot` and `humans` of a bundled example."""
    import json

    def read(name):
        with open(os.path.join(ROOT, "examples", name, "robot.json")) as f:
            robot = json.load(f)
        with open(os.path.join(ROOT, "examples", name, "humans.json")) as f:
            humans = json.load(f)
        return robot, humans

    return read


@pytest.fixture
def solve():
    """What the command line's `solve` asks and ends with, for a truth set."""
    import json

    def run(name, subgoals):
        out = subprocess.run(
            [BINARY, "solve", os.path.join(ROOT, "examples", name, "robot.json"),
             os.path.join(ROOT, "examples", name, "humans.json"), "--subgoals", ",".join(subgoals) or ","],
            check=True, capture_output=True, text=True).stdout
        body = json.loads(out)
        return body["queries"], body["outcome"]

    return run
