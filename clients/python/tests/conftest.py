"""Starts the real release server (``target/release/hexaslide serve``) on loopback ports.

``HEXASLIDE_BIN`` overrides the binary. Each server is a subprocess; its ports are read from
its start-up log line (``http=ADDR grpc=ADDR``).
"""

import os
import pathlib
import re
import subprocess
import threading
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
BIN = os.environ.get("HEXASLIDE_BIN", str(ROOT / "target" / "release" / "hexaslide"))


class Server:
    def __init__(self, env=None, args=()):
        if not os.path.exists(BIN):
            pytest.fail(f"no server binary at {BIN}: run `cargo build --release` first (or set HEXASLIDE_BIN)")
        e = dict(os.environ, HEXASLIDE_LOG_FORMAT="text", RUST_LOG="info")
        e.update(env or {})
        self.proc = subprocess.Popen(
            [BIN, "serve", "--http", "127.0.0.1:0", "--grpc", "127.0.0.1:0", *args],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            env=e,
            text=True,
        )
        deadline = time.time() + 30
        self.http = self.grpc = None
        seen = []
        while time.time() < deadline:
            line = self.proc.stderr.readline()
            if not line:
                break
            seen.append(line)
            m = re.search(r"http=(\S+) grpc=(\S+)", line)
            if m:
                self.http, self.grpc = m.group(1), m.group(2)
                break
        if self.grpc is None:
            self.proc.kill()
            pytest.fail("the server did not start:\n" + "".join(seen))
        # Drain the log so that the server never blocks on a full pipe.
        threading.Thread(target=lambda: [None for _ in self.proc.stderr], daemon=True).start()

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


@pytest.fixture(scope="session")
def server():
    s = Server()
    yield s
    s.stop()


@pytest.fixture
def make_server():
    started = []

    def make(env=None, args=()):
        s = Server(env, args)
        started.append(s)
        return s

    yield make
    for s in started:
        s.stop()

