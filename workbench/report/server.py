"""The local web server of ``workbench report --serve``: the current page on ``/`` and, on
``/events``, a server-sent event each time a new page is published, so the open page reloads itself
(``static/live.js``). It listens on 127.0.0.1 only, serves nothing but those pages, and is
standard library only (``http.server`` on threads).

Routes: ``/`` (and ``/report.html``) the page, with the live script added; ``/events`` the event
stream (``data: {"version": n, "kind": …}`` per page, a comment every 15 s to keep it open);
``/status`` the current page's version, kind, pending parts, build time and when the report was on
disk, as JSON; ``/img/<sha256>.png`` and ``/fig/<artifact key>/<file>`` the page's figures. The page
on disk embeds its figures as data URIs (it opens with no server); the served page names them by
the hash of their bytes, or by the key of what they show when they are drawn in the background
(:mod:`workbench.report.render`: such a request waits until that figure is drawn, and moves it
to the front of the queue), so a reload after an edit transfers and decodes only the figures
that changed (the others come from the browser's cache: the paper report's page goes from about
9.6 MB to under 1 MB).
"""

from __future__ import annotations

import base64
import hashlib
import json
import re
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from workbench.report.widgets import asset

_DATA_PNG = re.compile(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"')

WAITING = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>report: building</title></head>"
           "<body><p>The first build is running; this page shows the report as soon as it is there.</p></body></html>\n")


class LiveServer:
    """Serve the published pages of a :class:`~workbench.report.live.LiveReport` on localhost."""

    def __init__(self, port: int = 8017, host: str = "127.0.0.1"):
        self._cond = threading.Condition()
        self.page: Any = None
        self.served = ""                 # the current page as served: figures by URL
        self.images: dict[str, bytes] = {}
        self.version = 0
        self.closed = False
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, format: str, *args: Any) -> None:   # quiet: the terminal shows builds
                return

            def do_GET(self) -> None:
                path = self.path.split("?", 1)[0]
                if path in ("/", "/report.html", "/index.html"):
                    self._send(200, "text/html; charset=utf-8", server.html().encode("utf-8"))
                elif path == "/events":
                    server.stream(self)
                elif path == "/favicon.ico":
                    self._send(204, "image/x-icon", b"")
                elif path.startswith("/img/") and path[5:] in server.images:
                    self._send(200, "image/png", server.images[path[5:]], cache="max-age=31536000, immutable")
                elif path.startswith("/fig/") and (data := server.figure(path[5:])) is not None:
                    self._send(200, "image/png", data, cache="max-age=31536000, immutable")
                elif path == "/status":
                    self._send(200, "application/json", json.dumps(server.status()).encode("utf-8"))
                else:
                    self._send(404, "text/plain; charset=utf-8", b"not found\n")

            def _send(self, code: int, kind: str, body: bytes, cache: str = "no-store") -> None:
                self.send_response(code)
                self.send_header("Content-Type", kind)
                self.send_header("Content-Length", str(len(body)))
                self.send_header("Cache-Control", cache)
                self.end_headers()
                self.wfile.write(body)

        self.httpd = ThreadingHTTPServer((host, port), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, name="workbench-serve", daemon=True)

    @property
    def url(self) -> str:
        host, port = self.httpd.server_address[:2]
        return f"http://{host.decode() if isinstance(host, bytes) else host}:{port}/"

    def start(self) -> "LiveServer":
        self.thread.start()
        return self

    def close(self) -> None:
        with self._cond:
            self.closed = True
            self._cond.notify_all()
        self.httpd.shutdown()
        self.httpd.server_close()

    def publish(self, page: Any) -> None:
        """Make ``page`` (a :class:`~workbench.report.live.Published`) the current one and tell
        every open page."""
        images: dict[str, bytes] = {}

        def by_url(m: re.Match[str]) -> str:
            data = base64.b64decode(m.group(1))
            name = hashlib.sha256(data).hexdigest()[:32] + ".png"
            images[name] = data
            return f'src="/img/{name}"'

        served = _DATA_PNG.sub(by_url, page.html)
        with self._cond:
            self.images = {**self.images, **images} if len(self.images) < 400 else {**images}
            self.page = page
            self.served = served
            self.version = page.version
            self._cond.notify_all()

    def figure(self, path: str) -> bytes | None:
        """A figure of the current page by ``<artifact key>/<file>`` (a PNG under ``figures/``),
        waiting while it is drawn; None for anything else."""
        page = self.page
        key, _, rel = path.partition("/")
        if page is None or page.figures is None or not re.fullmatch(r"[0-9a-f]{20}", key) or \
                not re.fullmatch(r"figures/[A-Za-z0-9_.+-]+\.png", rel) or ".." in rel:
            return None
        return page.figures(key, rel)

    def status(self) -> dict[str, Any]:
        p = self.page
        if p is None:
            return {"version": 0, "kind": "building", "pending": [], "seconds": None}
        return {"version": p.version, "kind": p.kind, "pending": p.pending, "seconds": p.seconds, "cpu_s": p.cpu_s,
                "problems": p.problems, "on_disk_s": p.on_disk, "on_disk_cpu_s": p.disk_cpu_s,
                "stages": [[name, wall, cpu] for name, wall, cpu in p.stages]}

    def html(self) -> str:
        """The current page with the live script added."""
        p = self.page
        text = WAITING if p is None else self.served
        version, kind = (0, "building") if p is None else (p.version, p.kind)
        script = (f"<style>.wb-live{{position:fixed;right:.6em;bottom:.6em;background:#222;color:#fff;font-size:.8em;"
                  f"padding:.3em .6em;border-radius:3px;opacity:.85;z-index:10}}</style>"
                  f"<script>window.wbLive = {json.dumps({'version': version, 'kind': kind})};</script>"
                  f"<script>{asset('live.js')}</script>")
        at = text.rfind("</body>")
        return text[:at] + script + text[at:] if at >= 0 else text + script

    def stream(self, handler: BaseHTTPRequestHandler) -> None:
        """Server-sent events: one per published page after the version the page has."""
        query = handler.path.partition("?")[2]
        seen = 0
        for part in query.split("&"):
            if part.startswith("since=") and part[6:].isdigit():
                seen = int(part[6:])
        handler.send_response(200)
        handler.send_header("Content-Type", "text/event-stream")
        handler.send_header("Cache-Control", "no-store")
        handler.end_headers()
        try:
            while True:
                with self._cond:
                    if self.version == seen and not self.closed:
                        self._cond.wait(15.0)
                    closed, version, page = self.closed, self.version, self.page
                if closed:
                    return
                if version != seen and page is not None:
                    seen = version
                    handler.wfile.write(f"data: {json.dumps({'version': version, 'kind': page.kind})}\n\n".encode())
                else:
                    handler.wfile.write(b": waiting\n\n")
                handler.wfile.flush()
        except (BrokenPipeError, ConnectionResetError):
            return
