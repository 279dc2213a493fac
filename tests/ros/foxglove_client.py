"""A Foxglove WebSocket client for the tests, written from the protocol (``foxglove.sdk.v1``),
not from the product: JSON text frames (``serverInfo``, ``advertise``, ``subscribe``), binary
message frames (opcode 1, subscription id uint32, log time uint64, payload), protobuf payloads
decoded with the FileDescriptorSet each channel advertises, JSON payloads with json."""

from __future__ import annotations

import base64
import contextlib
import json
import struct
import threading
import time
from collections import defaultdict
from typing import Any

from websockets.sync.client import connect

SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01


def protobuf_class(schema_name: str, schema_b64: str) -> Any:
    """The message class of a protobuf channel, from its advertised FileDescriptorSet."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for f in files.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


class FoxgloveClient:
    """Connects, learns the channels, subscribes to ``topics`` (all if None) and, unless
    ``read`` is False, receives in a thread: ``messages[topic]`` is a list of
    ``(log_time, decoded)``. With ``read`` False it never reads after subscribing (a client
    that stalls)."""

    def __init__(self, port: int, topics: set[str] | None = None, read: bool = True,
                 timeout: float = 10.0) -> None:
        self._stack = contextlib.ExitStack()
        self.ws = self._stack.enter_context(connect(
            f'ws://127.0.0.1:{port}', subprotocols=[SUBPROTOCOL], open_timeout=timeout))
        self.channels: dict[int, dict] = {}
        self.messages: dict[str, list[tuple[int, Any]]] = defaultdict(list)
        self._decoders: dict[int, Any] = {}
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and (topics is None and not self.channels or
                                               topics is not None and not topics <= {
                                                   c['topic'] for c in self.channels.values()}):
            try:
                frame = self.ws.recv(timeout=0.5)
            except TimeoutError:
                if self.channels and topics is None:
                    break
                continue
            self._text(frame)
        wanted = [c for c in self.channels.values() if topics is None or c['topic'] in topics]
        self.by_subscription = {k: c for k, c in enumerate(wanted)}
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': k, 'channelId': c['id']} for k, c in self.by_subscription.items()]}))
        self._stop = threading.Event()
        self.thread = None
        if read:
            self.thread = threading.Thread(target=self._read, daemon=True)
            self.thread.start()

    def _text(self, frame: Any) -> None:
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get('op') == 'advertise':
                for c in msg['channels']:
                    self.channels[c['id']] = c

    def _decode(self, channel: dict, payload: bytes) -> Any:
        if channel['encoding'] == 'json':
            return json.loads(payload)
        if channel['id'] not in self._decoders:
            self._decoders[channel['id']] = protobuf_class(channel['schemaName'],
                                                           channel['schema'])
        return self._decoders[channel['id']].FromString(payload)

    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                frame = self.ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            except Exception:          # the server went away: the run is over
                return
            if isinstance(frame, str):
                self._text(frame)
                continue
            op, sub, log_time = struct.unpack_from('<BIQ', frame)
            if op != MESSAGE_DATA or sub not in self.by_subscription:
                continue
            channel = self.by_subscription[sub]
            self.messages[channel['topic']].append((log_time,
                                                    self._decode(channel, frame[13:])))

    def close(self) -> None:
        self._stop.set()
        if self.thread is not None:
            self.thread.join(5.0)
        try:
            self._stack.close()
        except Exception:          # already closed by the server
            pass
