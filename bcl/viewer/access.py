"""Who may use a running viewer. Every request must name this server in its Host (and in its
Origin, when a browser sends one), which stops DNS rebinding (another site's name made to
resolve to 127.0.0.1) and other sites' pages; the page and the WebSocket also need the
start's secret token, which stops other local users and processes, who can reach a loopback
port too. Static assets stay public: they are the package's files and reveal nothing."""
from __future__ import annotations

import html
import ipaddress
import re
import secrets
import socket
import tempfile
import webbrowser
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import web

LOOPBACK = ("127.0.0.1", "localhost", "::1")
WILDCARD = ("", "0.0.0.0", "::")   # --host values that listen on every interface
PUBLIC = ("/static/", "/favicon.ico")


# a Host header or an Origin's netloc: a name or an IPv4 address, or an IPv6 address in
# brackets, then an optional port; nothing else (no user part, no path, no spaces)
NETLOC = re.compile(r"(?:[A-Za-z0-9.-]+|\[[0-9A-Fa-f:.]+\])(?::[0-9]{1,5})?")


def _hostname(netloc: str) -> str | None:
    """The host name of a Host header or an Origin's netloc (lowercase, no brackets, no
    port), or None where it is not one (`evil@localhost` is not: urlsplit would read it as
    user 'evil' at localhost)."""
    if not NETLOC.fullmatch(netloc):
        return None
    try:
        return urlsplit("//" + netloc).hostname
    except ValueError:   # a bad port
        return None


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class Access:
    """The names a request may give as its Host and the token it must carry. Ports are not
    checked: a tunnel (ssh -L) changes the port, not what the name says about the site."""
    token: str
    names: frozenset[str]
    any_ip: bool = False   # listening on every interface: any address literal (no DNS name
                           # can be rebound through one), besides the names

    @classmethod
    def for_host(cls, host: str, token: str | None = None) -> Access:
        """Loopback and the `--host` the server listens on; every interface: the machine's
        own names and any address."""
        names = {*LOOPBACK, host.strip("[]").lower()}
        any_ip = host.strip("[]") in WILDCARD   # --host [::] listens on every interface too
        if any_ip:
            names |= {socket.gethostname().lower(), socket.getfqdn().lower()}
        return cls(token or secrets.token_urlsafe(24), frozenset(names - {""}), any_ip)

    def knows(self, name: str | None) -> bool:
        return name is not None and (name in self.names or self.any_ip and _is_ip(name))

    def refusal(self, request: web.Request) -> str | None:
        """Why `request` is refused, in one line, or None where it may go on."""
        host = request.headers.get("Host", "")
        if not self.knows(_hostname(host)):
            return (f"Host {host[:80]!r} is not a name this server was started for "
                    f"({', '.join(sorted(self.names))}); open the URL bcl view printed")
        origin = request.headers.get("Origin")
        if origin is not None:
            parts = urlsplit(origin)
            if parts.scheme != "http" or not self.knows(_hostname(parts.netloc)):
                return f"requests from the page {origin[:80]!r} (another site) are refused"
        if request.path.startswith(PUBLIC):
            return None
        given = request.query.get("token", "")
        if not secrets.compare_digest(given.encode(), self.token.encode()):
            return ("no valid token: open the URL bcl view printed (it ends in ?token=...)"
                    if given == "" else "wrong token: open the URL bcl view printed")
        return None


def guard(access: Access) -> Callable[..., Awaitable[web.StreamResponse]]:
    """The middleware that refuses, with 403 and one line of text, every request `access`
    does not allow, before any handler runs."""
    @web.middleware
    async def check(request: web.Request, handler) -> web.StreamResponse:
        why = access.refusal(request)
        if why is not None:
            raise web.HTTPForbidden(text=f"bcl view: {why}\n")
        return await handler(request)
    return check



def open_privately(url: str) -> Path:
    """Open `url` in the system browser through a page in a private folder (0700) that
    forwards to it, as Jupyter does: a browser's command line, which other local users can
    read, then holds the page's path, not the token. The folder, for the caller to remove
    when the server stops."""
    folder = Path(tempfile.mkdtemp(prefix="bcl-view-"))
    page = folder / "open.html"
    href = html.escape(url, quote=True)
    page.write_text(f'<!doctype html><meta charset="utf-8"><meta http-equiv="refresh" '
                    f'content="0;url={href}"><title>bcl view</title><p><a href="{href}">'
                    f'open bcl view</a></p>\n')
    webbrowser.open(page.as_uri())
    return folder
