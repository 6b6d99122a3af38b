"""Serve the built site with HTTP byte ranges: ``make serve`` and the browser tests use it.

Python's :mod:`http.server` answers every request with the whole file and status 200. A
browser then cannot seek in a video: it asks for the bytes from the new position, gets the
file from its start again and snaps back to 0. Every real web host answers ``Range``
requests with ``206 Partial Content``; this handler does too (a single range per request,
which is what browsers send for media), so ``make serve`` shows the site as it will be
hosted.

Run it as ``python docs/_ext/serve_site.py [--port 8000] [--bind 127.0.0.1] DIRECTORY``.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import re
from pathlib import Path
from typing import Any, BinaryIO

__all__ = [
    "QuietRangeRequestHandler",
    "RangeRequestHandler",
    "main",
    "make_server",
    "parse_range",
]

_RANGE = re.compile(r"^bytes=(\d*)-(\d*)$")


def parse_range(header: str, size: int) -> tuple[int, int] | None:
    """The first byte range of a ``Range`` header, as inclusive ``(start, end)``.

    Parameters
    ----------
    header : str
        The header's value, e.g. ``"bytes=100-"``, ``"bytes=0-499"`` or ``"bytes=-500"``
        (the last 500 bytes). Only the first of several ranges is honoured.
    size : int
        Size of the file in bytes.

    Returns
    -------
    tuple of int or None
        ``(start, end)`` clipped to the file, or None when the header is not a byte range
        this handler understands (the whole file is then sent, as the standard allows).

    Raises
    ------
    ValueError
        When the range starts past the end of the file (answered with status 416).
    """
    match = _RANGE.match(header.split(",")[0].strip())
    if match is None or match.group(1) == match.group(2) == "":
        return None
    first, last = match.groups()
    if first:
        start = int(first)
        end = min(int(last), size - 1) if last else size - 1
    else:  # a suffix range: the last N bytes
        start, end = max(size - int(last), 0), size - 1
    if start >= size or start > end:
        raise ValueError(f"range {header!r} outside a file of {size} bytes")
    return start, end


class RangeRequestHandler(http.server.SimpleHTTPRequestHandler):
    """Static files from a directory, with single byte ranges (status 206) and a quiet log.

    Parameters
    ----------
    *args, **kwargs
        As for :class:`http.server.SimpleHTTPRequestHandler` (``directory=`` included).
    """

    #: Bytes left to send of the current ranged response (None: send the whole file).
    _range_left: int | None = None
    #: Log every request (``make serve``) or none (the tests).
    verbose: bool = True

    def log_message(self, format: str, *args: Any) -> None:
        """Log like :mod:`http.server`, unless the handler is quiet."""
        if self.verbose:
            super().log_message(format, *args)

    def end_headers(self) -> None:
        """Announce byte ranges on every response, so a browser knows it may seek."""
        self.send_header("Accept-Ranges", "bytes")
        super().end_headers()

    def send_head(self) -> Any:
        """Answer ``Range`` requests for files with 206 (or 416); anything else as usual."""
        self._range_left = None
        header = self.headers.get("Range")
        path = Path(self.translate_path(self.path))
        if not header or not path.is_file():
            return super().send_head()
        size = path.stat().st_size
        try:
            span = parse_range(header, size)
        except ValueError:
            self.send_response(416, "Range Not Satisfiable")
            self.send_header("Content-Range", f"bytes */{size}")
            self.send_header("Content-Length", "0")
            self.end_headers()
            return None
        if span is None:
            return super().send_head()
        start, end = span
        f = path.open("rb")
        f.seek(start)
        self.send_response(206, "Partial Content")
        self.send_header("Content-Type", self.guess_type(str(path)))
        self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Content-Length", str(end - start + 1))
        self.send_header("Last-Modified", self.date_time_string(int(path.stat().st_mtime)))
        self.end_headers()
        self._range_left = end - start + 1
        return f

    def copyfile(self, source: BinaryIO, outputfile: Any) -> None:  # type: ignore[override]
        """Send the whole file, or only the requested range."""
        left = self._range_left
        if left is None:
            super().copyfile(source, outputfile)
            return
        while left > 0:
            chunk = source.read(min(64 * 1024, left))
            if not chunk:
                break
            outputfile.write(chunk)
            left -= len(chunk)
        self._range_left = None


class QuietRangeRequestHandler(RangeRequestHandler):
    """:class:`RangeRequestHandler` without the request log (for the tests)."""

    verbose = False


def make_server(
    directory: str | Path, bind: str = "127.0.0.1", port: int = 8000, *, quiet: bool = False
) -> http.server.ThreadingHTTPServer:
    """A threading HTTP server of ``directory`` with byte ranges.

    Parameters
    ----------
    directory : str or path-like
        The built site.
    bind : str, optional
        Address to listen on.
    port : int, optional
        Port (0: any free port).
    quiet : bool, optional
        Do not log requests.

    Returns
    -------
    http.server.ThreadingHTTPServer
        Call ``serve_forever()`` on it.
    """
    cls = QuietRangeRequestHandler if quiet else RangeRequestHandler
    handler = functools.partial(cls, directory=str(directory))
    server = http.server.ThreadingHTTPServer((bind, port), handler)
    server.daemon_threads = True
    return server


def main(argv: list[str] | None = None) -> None:
    """Command line of ``make serve``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", help="the built site, e.g. docs/_build/html")
    parser.add_argument("--bind", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8000)
    args = parser.parse_args(argv)
    if not (Path(args.directory) / "index.html").is_file():
        parser.exit(2, f"serve_site: no index.html in {args.directory}; run `make html`\n")
    server = make_server(args.directory, args.bind, args.port)
    host, port = server.server_address[:2]
    print(f"Serving {args.directory} on http://{host}:{port}/ (byte ranges on; Ctrl+C stops)")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()


if __name__ == "__main__":
    main()
