"""The live view against a real client: `aml run --live` served over Foxglove's WebSocket
protocol, read by the `websockets` package (no code shared with the server).

    python tests/live/check_live.py --aml target/debug/aml

Checks: the channels advertised are the trace's, with their schemas (protobuf by default, JSON
with --trace-encoding json; /joints and /tf decoded with the schema advertised); what is written once
(/robot_description, /tf_static, /scene) reaches a client that connects later; /joints and
/tf arrive at the pace's rate (at --pace 1, 1,000 ticks a second within 10 %); two clients at
once; a client that leaves mid-run, or stops reading, changes nothing; a port in use is a clear error (exit 2);
the run's output is the same with and without the view. Exits 1 on the first failure.
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import json
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory, json_format

TOPICS = ["/tf", "/tf_static", "/robot_description", "/scene", "/joints", "/sensors", "/program", "/motion", "/monitor", "/log"]
SUBPROTOCOL = "foxglove.sdk.v1"


def fail(message: str) -> None:
    print(f"FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def start(aml: str, program: Path, *flags: str) -> tuple[subprocess.Popen[str], str]:
    """Starts `aml run` with a live view on a free port; the process and the server's URL."""
    proc = subprocess.Popen(
        [aml, "run", "--live=127.0.0.1:0", *flags, str(program)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stderr is not None
    line = proc.stderr.readline()
    if "live view on ws://" not in line:
        proc.kill()
        fail(f"aml did not say where the live view is: {line!r}")
    return proc, line.split("live view on ", 1)[1].split()[0]


class Client:
    """A Foxglove WebSocket client: the advertised channels, and the messages of those it
    subscribed to, each with its log time and when it arrived."""

    def __init__(self) -> None:
        self.channels: dict[str, dict[str, Any]] = {}
        self.received: dict[str, list[tuple[int, float, bytes]]] = {}

    async def run(self, url: str, topics: list[str], seconds: float) -> None:
        async with websockets.connect(url, subprotocols=[websockets.Subprotocol(SUBPROTOCOL)], max_size=None) as ws:
            if ws.subprotocol != SUBPROTOCOL:
                fail(f"the server chose the subprotocol {ws.subprotocol!r}")
            by_sub: dict[int, str] = {}
            subscribed = False
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                try:
                    message = await asyncio.wait_for(ws.recv(), timeout=max(0.01, end - time.monotonic()))
                except asyncio.TimeoutError:
                    break
                except websockets.ConnectionClosed:
                    break
                if isinstance(message, str):
                    op = json.loads(message)
                    if op.get("op") == "advertise":
                        for channel in op["channels"]:
                            self.channels[channel["topic"]] = channel
                    if not subscribed and all(t in self.channels for t in topics):
                        subs = [{"id": i + 1, "channelId": self.channels[t]["id"]} for i, t in enumerate(topics)]
                        by_sub = {i + 1: t for i, t in enumerate(topics)}
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                        subscribed = True
                else:
                    if message[0] != 1:
                        continue
                    sub, log_time = struct.unpack_from("<IQ", message, 1)
                    topic = by_sub.get(sub)
                    if topic is not None:
                        self.received.setdefault(topic, []).append((log_time, time.monotonic(), message[13:]))


def decoder(channel: dict[str, Any]) -> Any:
    """Decodes a channel's messages with the schema it was advertised with, to a dict."""
    if channel["encoding"] == "json":
        return json.loads
    if channel["encoding"] != "protobuf" or channel.get("schemaEncoding") != "protobuf":
        fail(f"{channel['topic']} is advertised as {channel['encoding']} / {channel.get('schemaEncoding')}")
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for file in files.file:
        pool.Add(file)
    message = message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))
    return lambda data: json_format.MessageToDict(message.FromString(data), preserving_proto_field_name=True)


def check_contents(client: Client, encoding: str) -> None:
    """The channels are advertised in `encoding` (the URDF always JSON), and the last /joints
    and a /tf decoded with their schemas say where the arm is: JX at 10 in."""
    for topic, channel in client.channels.items():
        expected = "json" if topic == "/robot_description" else encoding
        schema_encoding = {"json": "jsonschema", "protobuf": "protobuf"}[expected]
        if channel["encoding"] != expected or channel.get("schemaEncoding") != schema_encoding:
            fail(f"{topic} is advertised as {channel['encoding']}/{channel.get('schemaEncoding')}, expected {expected}")
        if not channel.get("schemaName") or not channel.get("schema"):
            fail(f"{topic} is advertised without its schema: {channel}")
    joints = decoder(client.channels["/joints"])(client.received["/joints"][-1][2])
    jx = joints["position"][joints["names"].index("JX")]
    if abs(jx - 10) > 1e-6 or len(joints["velocity"]) != len(joints["names"]):
        fail(f"the last /joints decoded to {joints}")
    tf = [decoder(client.channels["/tf"])(m[2]) for m in client.received["/tf"]]
    frames = {t["child_frame_id"] for message in tf for t in message.get("transforms", [])}
    if "hand" not in frames:
        fail(f"/tf decoded to frames {sorted(frames)}")


def playback_request(play: bool, speed: float, seek_ns: int | None, request_id: str) -> bytes:
    """A client's playback control request (binary opcode 3)."""
    rid = request_id.encode()
    return struct.pack("<BBfBQI", 3, 0 if play else 1, speed, 1 if seek_ns is not None else 0, seek_ns or 0, len(rid)) + rid


async def check_playback(url: str) -> None:
    """Against `aml replay --live`: the capabilities, paused at the start with the latched
    messages sent, play at 2x (the trace's time twice as fast as the wall's), a seek."""
    async with websockets.connect(url, subprotocols=[websockets.Subprotocol(SUBPROTOCOL)], max_size=None) as ws:
        info = json.loads(await ws.recv())
        if not {"playbackControl", "time"} <= set(info.get("capabilities", [])):
            fail(f"the replay server offers {info.get('capabilities')}, not playbackControl and time")
        channels: dict[str, Any] = {}
        while len(channels) < len(TOPICS):
            op = json.loads(await ws.recv())
            if op.get("op") == "advertise":
                channels.update({c["topic"]: c for c in op["channels"]})
        topics = ["/joints", "/robot_description"]
        subs = [{"id": i + 1, "channelId": channels[t]["id"]} for i, t in enumerate(topics)]
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        got: dict[str, list[tuple[int, float]]] = {t: [] for t in topics}
        states: list[bytes] = []

        async def listen(seconds: float) -> None:
            end = time.monotonic() + seconds
            while (left := end - time.monotonic()) > 0:
                try:
                    message = await asyncio.wait_for(ws.recv(), timeout=left)
                except asyncio.TimeoutError:
                    return
                if isinstance(message, bytes) and message[0] == 1:
                    sub, ns = struct.unpack_from("<IQ", message, 1)
                    got[topics[sub - 1]].append((ns, time.monotonic()))
                elif isinstance(message, bytes) and message[0] == 5:
                    states.append(message)

        await listen(0.4)
        if not got["/robot_description"]:
            fail("a paused replay sent no /robot_description to a new client")
        if got["/joints"]:
            fail(f"a paused replay sent {len(got['/joints'])} /joints")
        await ws.send(playback_request(True, 2.0, None, "play"))
        await listen(1.0)
        joints = got["/joints"]
        if len(joints) < 100 or not states or b"play" not in states[0]:
            fail(f"playing: {len(joints)} /joints, playback states {states!r}")
        later = [j for j in joints if j[1] >= joints[0][1] + 0.2]
        ratio = (later[-1][0] - later[0][0]) / 1e9 / (later[-1][1] - later[0][1])
        if not (1.5 <= ratio <= 2.5):
            fail(f"at speed 2 the trace's time ran {ratio:.2f} times the wall's")
        await ws.send(playback_request(True, 1.0, 3_000_000_000, "seek"))
        asked = time.monotonic()
        await listen(0.5)
        # What was on its way before the seek may still arrive after it; once the first
        # message from 3 s on has come, everything after it is from 3 s on (one queue).
        after = [ns for ns, arrived in got["/joints"] if arrived >= asked]
        first = next((i for i, ns in enumerate(after) if ns >= 3_000_000_000), None)
        if first is None or min(after[first:]) < 3_000_000_000 or len(after) - first < 50:
            fail(f"after a seek to 3 s: /joints {after[:3]} ... ({len(after)})")


def rate_of(samples: list[tuple[int, float, bytes]], skip: float = 0.5) -> float:
    """Messages a second of wall time, after the first `skip` seconds of them."""
    if len(samples) < 2:
        return 0.0
    start = samples[0][1] + skip
    later = [s for s in samples if s[1] >= start]
    if len(later) < 2:
        return 0.0
    return (len(later) - 1) / (later[-1][1] - later[0][1])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--aml", required=True)
    aml = parser.parse_args().aml
    with tempfile.TemporaryDirectory() as tmp:
        program = Path(tmp) / "still.aml"
        program.write_text("MOVE(<JX>, <10>);\nDELAY(2.5);\nDISPLAY('done', TIME());\n")

        # One client, the whole protocol.
        proc, url = start(aml, program, "--pace", "1")
        client = Client()
        asyncio.run(client.run(url, ["/joints", "/tf", "/robot_description", "/tf_static", "/scene", "/log"], 2.2))
        out, err = proc.communicate(timeout=30)
        if proc.returncode != 0:
            fail(f"aml run --live exited {proc.returncode}: {err}")
        if sorted(client.channels) != sorted(TOPICS):
            fail(f"advertised {sorted(client.channels)}, expected the trace's {sorted(TOPICS)}")
        check_contents(client, "protobuf")
        robot = client.received.get("/robot_description", [])
        if not robot or b"<robot" not in robot[0][2]:
            fail("a client that connected after the start got no /robot_description")
        if not client.received.get("/tf_static") or not client.received.get("/scene"):
            fail("a client that connected after the start got no /tf_static or /scene")
        for topic in ["/joints", "/tf"]:
            rate = rate_of(client.received.get(topic, []))
            # /tf carries the moving frames at 100 Hz when they moved (and at events), and
            # every frame at least once a second.
            low = 900 if topic == "/joints" else 1
            if topic == "/tf" and rate > 150:
                fail(f"/tf at {rate:.0f} messages a second at --pace 1, expected 100 and the events'")
            if topic == "/joints" and not (900 <= rate <= 1100):
                fail(f"/joints at {rate:.0f} messages a second at --pace 1, expected 1000 within 10 %")
            if rate < low:
                fail(f"{topic} at {rate:.1f} messages a second")
        joints = client.received["/joints"]
        sim_span = (joints[-1][0] - joints[0][0]) / 1e9
        wall_span = joints[-1][1] - joints[0][1]
        if not (0.9 <= sim_span / wall_span <= 1.1):
            fail(f"{sim_span:.2f} s of simulated time in {wall_span:.2f} s of wall time at --pace 1")
        print(f"one client: {len(joints)} /joints at {rate_of(joints):.0f} a second; channels and schemas as the "
              "trace's, in protobuf, decoded")

        # Two clients at once, in JSON; the second leaves half-way.
        proc, url = start(aml, program, "--pace", "1", "--trace-encoding", "json")
        first, second = Client(), Client()

        async def both() -> None:
            await asyncio.gather(first.run(url, ["/joints", "/tf"], 2.2), second.run(url, ["/joints"], 0.8))

        asyncio.run(both())
        out_live, err = proc.communicate(timeout=30)
        if proc.returncode != 0:
            fail(f"aml run with a client that left exited {proc.returncode}: {err}")
        r1, r2 = rate_of(first.received.get("/joints", [])), rate_of(second.received.get("/joints", []), skip=0.2)
        if not (900 <= r1 <= 1100 and 900 <= r2 <= 1100):
            fail(f"two clients got /joints at {r1:.0f} and {r2:.0f} a second")
        check_contents(first, "json")
        print(f"two clients: {r1:.0f} and {r2:.0f} /joints a second in JSON; the second left after 0.8 s")

        # A client that subscribes to everything and then stops reading (its socket fills)
        # slows nothing: the others get every tick, the run ends on time.
        proc, url = start(aml, program, "--pace", "1")
        began = time.monotonic()
        ended: list[float] = []
        waiter = threading.Thread(target=lambda: (proc.wait(timeout=60), ended.append(time.monotonic())))
        waiter.start()
        reader = Client()

        async def stalled() -> None:
            async with websockets.connect(
                url, subprotocols=[websockets.Subprotocol(SUBPROTOCOL)], max_size=None, max_queue=2, close_timeout=0.1
            ) as ws:
                await ws.recv()
                advertised = json.loads(await ws.recv())
                subs = [{"id": i + 1, "channelId": c["id"]} for i, c in enumerate(advertised["channels"])]
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                await asyncio.sleep(2.6)

        async def stall_and_read() -> None:
            await asyncio.gather(stalled(), reader.run(url, ["/joints"], 2.2))

        asyncio.run(stall_and_read())
        waiter.join()
        assert proc.stdout is not None
        out = proc.stdout.read()
        took = ended[0] - began
        simulated = float(out.split()[-1])
        r = rate_of(reader.received.get("/joints", []))
        if proc.returncode != 0 or not (900 <= r <= 1100) or took > simulated + 1.5:
            fail(
                f"with a stalled client: exit {proc.returncode}, the other got {r:.0f} /joints a second, "
                f"the {simulated} s run took {took:.1f} s"
            )
        print(f"a stalled client: the other got {r:.0f} /joints a second; the {simulated} s run took {took:.1f} s")

        # The same output without the view.
        plain = subprocess.run([aml, "run", str(program)], capture_output=True, text=True, timeout=30)
        if plain.stdout != out_live:
            fail(f"the output differs with the live view: {plain.stdout!r} against {out_live!r}")

        # The REPL: `:live` on a free port (then real time), a client, `:live off`.
        repl = subprocess.Popen(
            [aml], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        assert repl.stdin is not None and repl.stderr is not None
        repl.stdin.write(":live 127.0.0.1:0\n")
        repl.stdin.flush()
        line = repl.stderr.readline()
        if "live view on ws://" not in line:
            repl.kill()
            fail(f"the REPL's :live said {line!r}")
        url = line.split("live view on ", 1)[1].split()[0]
        repl.stdin.write("DELAY(2);\nDELAY(1);\n:live off\nDISPLAY('after', TIME());\n")
        repl.stdin.close()
        at_prompt = Client()
        asyncio.run(at_prompt.run(url, ["/joints", "/program"], 2.6))
        assert repl.stdout is not None
        repl_out, repl_err = repl.stdout.read(), repl.stderr.read()
        repl.wait(timeout=30)
        if repl.returncode != 0 or "after 3.0" not in repl_out:
            fail(f"the REPL with :live exited {repl.returncode}: {repl_out!r} {repl_err!r}")
        r = rate_of(at_prompt.received.get("/joints", []), skip=0.3)
        if not (900 <= r <= 1100):
            fail(f"the REPL's live view sent /joints at {r:.0f} a second (real time by default)")
        if not any(b"DELAY" in m[2] for m in at_prompt.received.get("/program", [])):
            fail("the REPL's live view sent no /program statement")
        print(f"the REPL: :live, /joints at {r:.0f} a second at the default real time, :live off")

        # A trace served again with the app's playback controls (`aml replay --live`).
        trace = Path(tmp) / "still.mcap"
        recorded = subprocess.run([aml, "run", "--trace", str(trace), str(program)], capture_output=True, text=True)
        if recorded.returncode != 0:
            fail(f"recording the trace failed: {recorded.stderr}")
        player = subprocess.Popen(
            [aml, "replay", "--live=127.0.0.1:0", str(trace)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        assert player.stderr is not None
        line = player.stderr.readline()
        if "live on ws://" not in line:
            player.kill()
            fail(f"aml replay --live said {line!r}")
        url = line.split("live on ", 1)[1].split()[0]
        asyncio.run(check_playback(url))
        player.send_signal(signal.SIGINT)
        if player.wait(timeout=30) != 0:
            fail(f"aml replay --live exited {player.returncode} on Ctrl-C")
        print("replay --live: paused at the start, play at 2x, seek to 3 s, Ctrl-C ends it with 0")

        # A port in use.
        with socket.socket() as taken:
            taken.bind(("127.0.0.1", 0))
            taken.listen()
            port = taken.getsockname()[1]
            refused = subprocess.run(
                [aml, "run", f"--live=127.0.0.1:{port}", str(program)], capture_output=True, text=True, timeout=30
            )
        if refused.returncode != 2 or "cannot listen on 127.0.0.1:" not in refused.stderr:
            fail(f"a port in use gave exit {refused.returncode}: {refused.stderr!r}")
        print(f"a port in use: exit 2, {refused.stderr.strip().splitlines()[0]}")
    print("live view: all checks passed")


if __name__ == "__main__":
    main()
