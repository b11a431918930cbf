"""The viewer's web server (aiohttp): the page, and one WebSocket per browser tab.

Every request first passes security.Access (Host, Origin; the token for the
page and the WebSocket). Each tab's messages are read one at a time and
handed to messages.handle, which answers each one; session.Viewer renders.
At most MAX_TABS WebSockets are open at once; a message over MAX_MESSAGE
bytes closes its socket (aiohttp's limit).
"""
from __future__ import annotations

import asyncio
import json
import os

from aiohttp import WSMsgType, web

from .messages import MAX_MESSAGE, handle
from .security import Access
from .session import Viewer

STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
MAX_TABS = 16  # open WebSockets, all clients together


class Tab:
    """One browser tab's WebSocket. Sends wait for the socket to drain, so a tab
    that reads nothing holds back its own messages, not the server's memory."""

    def __init__(self, ws: web.WebSocketResponse):
        self.ws = ws
        self.closed = False
        self._sending = asyncio.Lock()

    async def send_error(self, message: str):
        await self._send([json.dumps({"type": "error", "message": message})])

    async def send_json(self, obj):
        await self._send([json.dumps(obj)])

    async def send_frame(self, header, data):
        await self._send([json.dumps(header), data])

    async def _send(self, parts):
        async with self._sending:  # a frame's header and image stay together
            try:
                for p in parts:
                    if self.closed or self.ws.closed:
                        return
                    if isinstance(p, bytes):
                        await self.ws.send_bytes(p)
                    else:
                        await self.ws.send_str(p)
            except (ConnectionError, RuntimeError):  # the tab went away
                self.closed = True


def make_app(viewer: Viewer, access: Access) -> web.Application:
    app = web.Application(client_max_size=MAX_MESSAGE, middlewares=[access.middleware])
    tabs = set()

    async def index(request):
        access.require_token(request)
        return web.FileResponse(os.path.join(STATIC, "index.html"), headers={"Cache-Control": "no-store"})

    async def websocket(request):
        access.require_token(request)
        if len(tabs) >= MAX_TABS:
            raise web.HTTPServiceUnavailable(text=f"tetvr view: refused: {MAX_TABS} tabs are open already\n")
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE, heartbeat=30)
        await ws.prepare(request)
        tab = Tab(ws)
        tabs.add(tab)
        try:
            await tab.send_json(await viewer.call(viewer.hello))
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    await handle(viewer, tab, msg.data)
                elif msg.type == WSMsgType.BINARY:
                    await tab.send_error("binary messages are not understood")
                elif msg.type == WSMsgType.ERROR:
                    break
        finally:
            tab.closed = True
            viewer.forget(tab)
            tabs.discard(tab)
        return ws

    async def on_shutdown(app):
        for tab in list(tabs):
            tab.closed = True
            await tab.ws.close()

    app.router.add_get("/", index)
    app.router.add_get("/ws", websocket)
    app.router.add_static("/static/", STATIC)
    app.on_shutdown.append(on_shutdown)
    return app
