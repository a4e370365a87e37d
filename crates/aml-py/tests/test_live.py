"""Shell(live=..., pace=...): the live view and pacing from Python, with a real client."""

from __future__ import annotations

import io
import json
import socket
import threading
import time

import pytest
from websockets.sync.client import connect

import aml


def test_a_shell_serves_its_run_to_a_client() -> None:
    with aml.Shell(live="127.0.0.1:0", output=io.StringIO()) as shell:
        address = shell.live
        assert address is not None and address.startswith("127.0.0.1:")
        topics: list[str] = []
        joints = 0

        def watch() -> None:
            nonlocal joints
            with connect(f"ws://{address}", subprotocols=["foxglove.sdk.v1"]) as ws:  # type: ignore[list-item]
                info = json.loads(ws.recv())
                assert info["op"] == "serverInfo"
                advertised = json.loads(ws.recv())
                topics.extend(c["topic"] for c in advertised["channels"])
                ids = {c["topic"]: c["id"] for c in advertised["channels"]}
                ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": ids["/joints"]}]}))
                end = time.monotonic() + 1.0
                while time.monotonic() < end:
                    try:
                        message = ws.recv(timeout=0.5)
                    except TimeoutError:
                        break
                    if isinstance(message, bytes) and message[0] == 1:
                        joints += 1

        client = threading.Thread(target=watch)
        client.start()
        time.sleep(0.3)
        started = time.monotonic()
        shell.run("DELAY(1);")
        took = time.monotonic() - started
        client.join()
    assert "/joints" in topics and "/robot_description" in topics
    # Real time by default with a view: a simulated second takes about a second.
    assert took >= 0.9
    assert joints > 500


def test_a_bad_live_address_or_pace_is_refused() -> None:
    with pytest.raises(aml.SetupError, match="not an address"):
        aml.Shell(live="nowhere")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        with pytest.raises(aml.SetupError, match="cannot listen"):
            aml.Shell(live=f"127.0.0.1:{taken.getsockname()[1]}")
    with pytest.raises(ValueError, match="pace"):
        aml.Shell(pace=0)
    with pytest.raises(TypeError):
        aml.Shell(live=8765)  # type: ignore[arg-type]


def test_a_paced_shell_takes_its_time_and_gets_the_same_result() -> None:
    with aml.Shell(pace=4, output=io.StringIO()) as paced, aml.Shell(output=io.StringIO()) as free:
        started = time.monotonic()
        paced.run("MOVE(<JX>, <10>); DELAY(1);")
        took = time.monotonic() - started
        free.run("MOVE(<JX>, <10>); DELAY(1);")
        assert paced.qposition() == free.qposition() and paced.time == free.time
    # About 1.8 simulated seconds at four times real time.
    assert took >= 0.3
