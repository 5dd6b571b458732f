"""
The live view's front door: a WebSocket server that speaks both names of Foxglove's protocol.

foxglove-sdk's server accepts only the subprotocol ``foxglove.sdk.v1`` and answers HTTP 400 to
``foxglove.websocket.v1``, the name open viewers (Lichtblick) and older Foxglove versions ask
for; no setting changes that (``rust/foxglove/src/websocket/handshake.rs`` hard-codes it).
The two names are the same protocol (Foxglove renamed it when the SDK replaced ws-protocol),
so this front (``websockets``) accepts either and relays every frame, unchanged and in order,
to and from the SDK's server, which it reaches on loopback under the name that server takes.
The SDK keeps doing the protocol (channels, subscriptions, client channels, its send queue
that drops for a slow viewer: a viewer that reads slowly slows the relay, and the SDK's
queue drops).
"""
from __future__ import annotations

import asyncio
import threading

from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.exceptions import ConnectionClosed

#: The name foxglove-sdk's server speaks, then the name of Foxglove's ws-protocol; a viewer
#: that offers both gets the first.
SDK_SUBPROTOCOL = "foxglove.sdk.v1"
SUBPROTOCOLS = (SDK_SUBPROTOCOL, "foxglove.websocket.v1")
#: How long starting or stopping the front may take [s].
START_TIMEOUT = STOP_TIMEOUT = 10.0


class SubprotocolFront:
    """
    Serve ``host:port`` (0: any free port) in front of the SDK server at ``host:upstream_port``.

    The front runs its own event loop on a daemon thread; ``port`` is where it listens.
    """

    def __init__(self, upstream_port: int, port: int, host: str = "127.0.0.1"):
        self._upstream = f"ws://{host}:{upstream_port}"
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, daemon=True,
                                        name="live-view-front")
        self._thread.start()
        try:
            self._server = asyncio.run_coroutine_threadsafe(
                self._serve(host, port), self._loop).result(START_TIMEOUT)
        except BaseException:
            self._stop_loop()
            raise
        self.port = self._server.sockets[0].getsockname()[1]

    async def _serve(self, host: str, port: int):
        # No permessage-deflate: the SDK's server offers none either, and compressing every
        # transform would cost the plant's process CPU on a 1 kHz run.
        return await serve(self._relay, host, port, subprotocols=list(SUBPROTOCOLS),
                           compression=None)

    async def _relay(self, viewer) -> None:
        try:
            async with connect(self._upstream, subprotocols=[SDK_SUBPROTOCOL],
                               compression=None, max_size=None) as sdk:
                pumps = [asyncio.create_task(_pump(viewer, sdk)),
                         asyncio.create_task(_pump(sdk, viewer))]
                _, pending = await asyncio.wait(pumps, return_when=asyncio.FIRST_COMPLETED)
                for pump in pending:
                    pump.cancel()
        except (OSError, ConnectionClosed):
            pass                        # the SDK's server is gone: the run is ending

    def close(self) -> None:
        """Close every viewer's connection and stop listening."""
        async def shut():
            self._server.close()
            await self._server.wait_closed()
        try:
            asyncio.run_coroutine_threadsafe(shut(), self._loop).result(STOP_TIMEOUT)
        finally:
            self._stop_loop()

    def _stop_loop(self) -> None:
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(STOP_TIMEOUT)
        if not self._thread.is_alive():
            self._loop.close()


async def _pump(source, sink) -> None:
    """Send on every frame ``source`` receives, text as text and binary as binary."""
    try:
        async for frame in source:
            await sink.send(frame)
    except ConnectionClosed:
        pass
