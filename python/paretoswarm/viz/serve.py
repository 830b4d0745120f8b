"""Serving a viewer page on this machine only: ``paretoswarm view PLAN --serve``.

The server answers on 127.0.0.1 with the page and nothing else: the page is read once
when serving starts (the viewers are single files, plotly embedded), and served at ``/``
and at ``/<its file name>``; every other path is 404, whatever it holds (``..``, encoded
dots or slashes, a link in the page's folder): no file of the folder is ever opened by a
request, and there is no listing. Only GET and HEAD are answered. A request whose Host is
not this server's own address is refused (421), so that a web page elsewhere cannot reach
the server through a name that resolves to 127.0.0.1 (DNS rebinding). Each connection has
a time limit, so a client that never finishes its request cannot hold the server.
"""

from __future__ import annotations

import http.server
import threading
from collections.abc import Callable
from pathlib import Path
from urllib.parse import quote, urlsplit

from ..errors import InvalidInputError
from ..formats._text import read_bytes
from ..limits import MAX_PLAN_BYTES
from ..names import terminal_text

HOST = "127.0.0.1"
#: Seconds a connection may take to send its request.
CONNECTION_SECONDS = 10
#: Headers of every answer: no caching, no sniffing, no framing by other sites, no referrer.
SAFE_HEADERS = {
    "Cache-Control": "no-store",
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Content-Security-Policy": "frame-ancestors 'none'",
    "Referrer-Policy": "no-referrer",
}


def _handler(page: bytes, name: str, log: Callable[[str], None] | None):
    paths = {"/", "/" + quote(name), "/" + name}

    class PageHandler(http.server.BaseHTTPRequestHandler):
        server_version = "paretoswarm"
        sys_version = ""
        timeout = CONNECTION_SECONDS

        def do_GET(self) -> None:  # noqa: N802 - the name http.server calls
            self._answer(with_body=True)

        def do_HEAD(self) -> None:  # noqa: N802
            self._answer(with_body=False)

        def _answer(self, with_body: bool) -> None:
            if not self._own_host():
                self._plain(421, "this server answers only to its own address\n", with_body)
                return
            if urlsplit(self.path).path not in paths:
                self._plain(404, "not found\n", with_body)
                return
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(page)))
            self._safe_headers()
            if with_body:
                self.wfile.write(page)

        def _own_host(self) -> bool:
            port = self.server.server_address[1]
            return self.headers.get("Host", "") in (f"{HOST}:{port}", f"localhost:{port}")

        def _plain(self, code: int, text: str, with_body: bool) -> None:
            body = text.encode()
            self.send_response(code)
            self.send_header("Content-Type", "text/plain; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self._safe_headers()
            if with_body:
                self.wfile.write(body)

        def _safe_headers(self) -> None:
            for key, value in SAFE_HEADERS.items():
                self.send_header(key, value)
            self.end_headers()

        def log_message(self, format: str, *args) -> None:  # noqa: A002 - http.server's name
            # The request line is the client's text: shown escaped, never raw on a terminal.
            if log is not None:
                log(terminal_text(format % args, 200))

    return PageHandler


class PageServer(http.server.ThreadingHTTPServer):
    """The server of one page (module text); ``url`` is where the page is."""

    daemon_threads = True

    def __init__(self, page_path: str | Path, port: int = 0, log: Callable[[str], None] | None = None):
        page_path = Path(page_path)
        page = read_bytes(page_path, MAX_PLAN_BYTES, "page")  # a regular file, read once
        if not 0 <= port <= 65535:
            raise InvalidInputError(f"the port must be between 0 and 65535, got {port}")
        try:
            super().__init__((HOST, port), _handler(page, page_path.name, log))
        except OSError as e:
            raise InvalidInputError(f"cannot serve on {HOST}:{port}: {e.strerror or e}") from None
        self.url = f"http://{HOST}:{self.server_address[1]}/{quote(page_path.name)}"


def serve_page(
    page_path: str | Path,
    port: int = 0,
    ready_callback: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
    log: Callable[[str], None] | None = None,
) -> None:
    """Serve the page at ``page_path`` on 127.0.0.1:``port`` (0: a free port) until Ctrl-C
    (KeyboardInterrupt, left to the caller) or until ``stop`` is set; ``ready_callback(url)``
    is called once the server listens. Raises `InvalidInputError` when the page cannot be
    read or the port cannot be had."""
    with PageServer(page_path, port, log) as server:
        if stop is not None:
            threading.Thread(target=lambda: (stop.wait(), server.shutdown()), daemon=True).start()
        if ready_callback is not None:
            ready_callback(server.url)
        server.serve_forever(poll_interval=0.2)
