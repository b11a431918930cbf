"""Who may talk to the viewer: the checks every HTTP request and WebSocket passes.

- Host: every request must name a host this server serves (127.0.0.1,
  localhost, [::1], or the --host given, each with the port), so a page
  from another site cannot reach it by DNS rebinding (pointing its own name
  at 127.0.0.1): the browser would send that name as the Host.
- Origin: a request that carries an Origin (every WebSocket a browser
  opens) must come from this server's own origin; `null` and foreign
  origins are refused.
- Token: the page and its WebSocket need the session's random token (as
  Jupyter's), printed in the URL that `tetvr view` shows and opens, so
  another user or program on the machine cannot watch or drive the
  session without it. The page passes it on the WebSocket's URL.

Refusals are 403 with a one-line reason; nothing is read or rendered first.
"""
from __future__ import annotations

import hmac
import ipaddress
import secrets
import socket

from aiohttp import hdrs, web

WILDCARDS = ("", "0.0.0.0", "::")
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")


def _bracketed(host: str) -> str:
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def _is_ip_literal(name: str) -> bool:
    try:
        ipaddress.ip_address(name[1:-1] if name.startswith("[") and name.endswith("]") else name)
        return True
    except ValueError:
        return False


class Access:
    """The session's token and the Host names it answers to."""

    def __init__(self, host: str, token: str = None):
        self.token = token or secrets.token_urlsafe(32)
        self.host = host
        self.wildcard = host in WILDCARDS
        names = set(LOOPBACK_NAMES)
        if not self.wildcard:
            names.add(_bracketed(host.lower()))
        else:  # listening on every interface: the machine's own names too, and any IP address
            names |= {socket.gethostname().lower(), socket.getfqdn().lower()}
        self.names = names
        self.port = None
        self.hosts = set()  # nothing is served until the port is known

    def bind(self, port: int):
        """The port the server listens on (known once it listens: --port 0 picks a free one)."""
        self.port = port
        self.hosts = {f"{n}:{port}" for n in self.names}
        if port == 80:  # a browser leaves out the default port
            self.hosts |= self.names

    def host_ok(self, host) -> bool:
        """Host: one of ours, with our port. Names are compared exactly (case aside), never resolved."""
        if not isinstance(host, str):
            return False
        host = host.strip().lower()
        if host in self.hosts:
            return True
        if self.wildcard and self.port is not None:  # an IP address cannot be rebound to another site
            name, _, port = host.rpartition(":")
            return (port == str(self.port) or (not name and self.port == 80)) and _is_ip_literal(name or host)
        return False

    def origin_ok(self, origin, host: str) -> bool:
        """Origin: absent (not a browser's request), or this very server as the page saw it."""
        if origin is None:
            return True
        origin = origin.strip().lower()
        host = host.strip().lower()
        return origin in (f"http://{host}", f"https://{host}")

    def token_ok(self, given) -> bool:
        return isinstance(given, str) and hmac.compare_digest(given.encode(), self.token.encode())

    def url(self) -> str:
        """The URL to open: the served address with the token."""
        shown = "127.0.0.1" if self.wildcard else _bracketed(self.host)
        return f"http://{shown}:{self.port}/?token={self.token}"

    @web.middleware
    async def middleware(self, request: web.Request, handler):
        host = request.headers.get(hdrs.HOST)
        if not self.host_ok(host):
            raise web.HTTPForbidden(text="tetvr view: refused: this server does not serve that Host\n")
        if not self.origin_ok(request.headers.get(hdrs.ORIGIN), host):
            raise web.HTTPForbidden(text="tetvr view: refused: a request from another origin\n")
        return await handler(request)

    def require_token(self, request: web.Request):
        if not self.token_ok(request.query.get("token")):
            raise web.HTTPForbidden(text="tetvr view: refused: open the URL that `tetvr view` printed "
                                         "(it carries this session's token)\n")
