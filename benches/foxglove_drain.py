#!/usr/bin/env python3
"""A Foxglove WebSocket client that costs next to nothing: it subscribes to
every channel a server advertises (/ga/generation last, which starts a run
given --foxglove-wait) and reads every byte without decoding, until the
server closes; then prints how many bytes it read. What a viewer on another
machine costs the server, without the viewer's own CPU.

    benches/foxglove_drain.py ws://127.0.0.1:PORT
"""

import json
import re
import socket
import sys


def frame(payload: bytes) -> bytes:
    """A masked text frame (the mask is zero: the payload goes as it is)."""
    n = len(payload)
    if n < 126:
        head = bytes([0x81, 0x80 | n])
    elif n < 65536:
        head = bytes([0x81, 0x80 | 126]) + n.to_bytes(2, "big")
    else:
        head = bytes([0x81, 0x80 | 127]) + n.to_bytes(8, "big")
    return head + b"\0\0\0\0" + payload


def main():
    addr = sys.argv[1].removeprefix("ws://")
    host, port = addr.rsplit(":", 1)
    s = socket.create_connection((host, int(port)))
    s.sendall(
        f"GET / HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        "Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n".encode()
    )
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)
    # Every channel is advertised before the answer to a first request.
    s.sendall(frame(b'{"op":"getParameters","parameterNames":[],"id":"fence"}'))
    buf = b""
    while b'"id":"fence"' not in buf:
        buf += s.recv(1 << 20)
    channels = {int(m[1]): m[2].decode() for m in re.finditer(rb'\{"id":(\d+),"topic":"([^"]+)"', buf)}
    order = sorted(channels, key=lambda i: channels[i] == "/ga/generation")
    subscribe = {"op": "subscribe", "subscriptions": [{"id": i, "channelId": i} for i in order]}
    s.sendall(frame(json.dumps(subscribe).encode()))
    total = len(buf)
    while chunk := s.recv(1 << 20):
        total += len(chunk)
    print(total)


if __name__ == "__main__":
    main()
