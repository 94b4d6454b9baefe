"""``taskcentric bedside serve`` (also ``python -m taskcentric.bedside.web``): its link,
its refusals, and a clean stop on Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from taskcentric.bedside.web.__main__ import main as web_main
from taskcentric.cli import main


def _serve_registered() -> bool:
    import inspect

    from taskcentric.bedside import cli

    return "add_serve_parser" in inspect.getsource(cli)


registered = pytest.mark.skipif(not _serve_registered(), reason="'bedside serve' is not "
                                "registered in taskcentric/bedside/cli.py yet")


@pytest.mark.parametrize("argv, pattern", [
    (["--host", "0.0.0.0"], "--host = '0.0.0.0' is not valid; expected 127.0.0.1 or localhost"),
    (["--port", "70000"], "argument --port: '70000' is not valid; expected a port number"),
    (["--speed", "0"], "argument --speed: '0' is not valid"),
    (["--camera-fps", "nan"], "argument --camera-fps"),
    (["--budget", "huge"], "argument --budget: invalid choice"),
    (["--room", "nowhere"], "nowhere"),
])
def test_bad_arguments_end_with_one_line_and_exit_2(argv, pattern, capsys):
    assert web_main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert pattern in err


@registered
def test_the_taskcentric_command_has_serve(capsys):
    assert main(["bedside", "serve", "--host", "example.org"]) == 2
    assert "--allow-remote" in capsys.readouterr().err


def test_serve_prints_its_link_and_stops_cleanly_on_ctrl_c(tmp_path):
    websockets = pytest.importorskip("websockets.sync.client")
    env = {**os.environ, "TASKCENTRIC_CACHE": str(tmp_path / "cache")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "taskcentric.bedside.web", "--port", "0", "--camera-fps", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        url = None
        t0 = time.monotonic()
        while url is None and time.monotonic() - t0 < 120:
            line = proc.stdout.readline()
            if not line:
                break
            if "http://" in line:
                url = line.strip()
        assert url is not None and url.startswith("http://127.0.0.1:"), proc.stderr.read()
        base, token = url.split("/?token=")
        ws_url = base.replace("http://", "ws://") + "/ws"
        with websockets.connect(ws_url) as ws:
            ws.send(json.dumps({"type": "hello", "token": token}))
            assert json.loads(ws.recv(timeout=10))["type"] == "welcome"
        with websockets.connect(ws_url) as ws:  # the token is needed
            ws.send(json.dumps({"type": "hello", "token": token[:-1]}))
            assert "wrong token" in json.loads(ws.recv(timeout=10))["message"]
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
