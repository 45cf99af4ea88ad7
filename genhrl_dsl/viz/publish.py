"""How a viewer scene leaves the process: a self-contained static page, or meshcat's live server.

The static page is what meshcat's `Visualizer.static_html()` returns, built without a server:
`static_html()` asks a running meshcat server for its scene tree, and the page it returns is
meshcat's viewer script (`viewer/dist/main.min.js`: three.js, dat.GUI and the viewer, 850 kB,
which references no URL) inlined in a `<script>`, followed by every command packed as meshcat
packs it (msgpack). meshcat's page decodes each command with a `fetch` of a `data:` URL, which
resolves asynchronously and in no fixed order; ours decodes the base64 in place with `atob`, in
order, before the page's load event. Nothing is fetched, so the page works offline and from
`file://`.

The live server is meshcat's own `ZMQWebSocketBridge`, run in this process so that both its
HTTP/websocket port and its ZMQ port bind to `host`: meshcat's launcher subprocess takes no
host, and the bridge itself binds only ZMQ to it (its `app.listen(port)` would listen on every
interface), so the HTTP side is bound here. The scene goes straight into the bridge's scene
tree, which it replays to every browser that connects; other programs may still draw into it
over ZMQ. SIGINT and SIGTERM stop it.
"""

from __future__ import annotations

import base64
import functools
import html
import json
import signal
import socket
from collections.abc import Callable, Sequence
from pathlib import Path

from genhrl_dsl.viz.meshcat_import import import_meshcat

PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var commands = {commands};
for (var i = 0; i < commands.length; i++) {{
  var text = atob(commands[i]);
  var bytes = new Uint8Array(text.length);
  for (var k = 0; k < text.length; k++) bytes[k] = text.charCodeAt(k);
  viewer.handle_command_bytearray(bytes);
}}
</script>
</body>
</html>
"""


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class ServeError(OSError):
    """The viewer's server could not bind its ports; the message is one line."""


def packed(command) -> bytes:
    """A meshcat command as its server sends it to a browser."""
    import umsgpack

    return umsgpack.packb(command.lower())


def viewer_script() -> str:
    """meshcat's bundled viewer script, as its own static pages inline it."""
    meshcat = import_meshcat()
    return (Path(meshcat.servers.zmqserver.VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")


def static_page(commands: Sequence, title: str) -> str:
    """A self-contained HTML page that shows the scene the commands draw (see the module)."""
    encoded = [base64.b64encode(packed(command)).decode("ascii") for command in commands]
    return PAGE.format(title=html.escape(title), viewer_script=viewer_script(), commands=json.dumps(encoded))


def serve(commands: Sequence, host: str, port: int | None, on_ready: Callable[[str], None]) -> None:
    """Serve the scene until SIGINT or SIGTERM; `on_ready` gets the page's URL once the ports
    are bound (port None: meshcat's first free port from 7000)."""
    bridge = _bridge(_ipv4(host), port)
    for command in commands:
        _store(bridge.tree, command.lower())
    loop = bridge.ioloop.asyncio_loop
    for number in STOP_SIGNALS:
        loop.add_signal_handler(number, bridge.ioloop.stop)
    try:
        on_ready(bridge.web_url)
        bridge.run()
    finally:
        for number in STOP_SIGNALS:
            loop.remove_signal_handler(number)
        bridge.zmq_stream.close(linger=0)


def _ipv4(host: str) -> str:
    """The IPv4 address of `host`: meshcat's bridge writes `tcp://{host}:{port}` for ZMQ, which
    takes neither names nor IPv6 (it would try its next 1,000 ports, then fail)."""
    try:
        return socket.getaddrinfo(host, None, socket.AF_INET)[0][4][0]
    except (socket.gaierror, UnicodeError) as error:
        reason = getattr(error, "strerror", None) or error
        raise ServeError(f"cannot serve the viewer on {host}: no IPv4 address ({reason})") from None


def _bridge(host: str, port: int | None):
    """meshcat's bridge with its HTTP port bound to `host` too, quiet about browsers that
    leave while the scene is being sent, and closing its ZMQ socket if it cannot start."""
    meshcat = import_meshcat()
    import zmq
    from tornado.websocket import WebSocketClosedError

    class LocalBridge(meshcat.servers.zmqserver.ZMQWebSocketBridge):
        def __init__(self) -> None:
            try:
                super().__init__(host=host, port=port)
            except BaseException:
                if hasattr(self, "zmq_stream"):
                    self.zmq_stream.close(linger=0)
                raise

        def make_app(self):
            app = super().make_app()
            app.listen = functools.partial(app.listen, address=self.host)
            return app

        def send_scene(self, websocket) -> None:
            """meshcat's `send_scene`, minding the futures of the writes, which the bridge
            drops: asyncio would print a traceback for each one a closed connection fails."""
            for node in meshcat.servers.tree.walk(self.tree):
                for message in (node.object, *node.properties, node.transform, node.animation):
                    if message is None:
                        continue
                    try:
                        websocket.write_message(message, binary=True).add_done_callback(_collect)
                    except WebSocketClosedError:
                        return

    try:
        return LocalBridge()
    except (OSError, zmq.ZMQError) as error:
        where = f"{host}:{port}" if port is not None else host
        raise ServeError(f"cannot serve the viewer on {where}: {getattr(error, 'strerror', None) or error}") from None


def _collect(write) -> None:
    """Retrieve a websocket write's outcome, so that a closed connection is not logged."""
    if not write.cancelled():
        write.exception()


def _store(tree, lowered: dict) -> None:
    """Put one command into the bridge's scene tree, as the bridge does with a ZMQ command."""
    import umsgpack

    find_node = import_meshcat().servers.tree.find_node
    node = find_node(tree, [part for part in lowered["path"].split("/") if part])
    data = umsgpack.packb(lowered)
    kind = lowered["type"]
    if kind == "set_object":
        node.object, node.properties = data, []
    elif kind == "set_transform":
        node.transform = data
    elif kind == "set_property":
        node.properties.append(data)
    elif kind == "set_animation":
        node.animation = data
