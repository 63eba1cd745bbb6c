"""Serves a folder on localhost cross-origin isolated (COOP and COEP), so
that the page's clock, performance.now(), counts in 5 µs steps rather
than the 100 µs it gives other pages: the bench's frame times then have
three decimals that mean something.
    python3 web/test/serve.py FOLDER PORT
"""
import functools
import http.server
import sys


class Isolated(http.server.SimpleHTTPRequestHandler):
    def end_headers(self):
        self.send_header("Cross-Origin-Opener-Policy", "same-origin")
        self.send_header("Cross-Origin-Embedder-Policy", "require-corp")
        super().end_headers()


folder, port = sys.argv[1], int(sys.argv[2])
http.server.ThreadingHTTPServer(("127.0.0.1", port), functools.partial(Isolated, directory=folder)).serve_forever()
