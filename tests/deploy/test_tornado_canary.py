"""Canary for deploy/worker.py's bound on what waits to be sent to one websocket.

``BoundedWrites`` subclasses Tornado's ``WebSocketProtocol13`` and is returned by the handler's
``get_websocket_protocol``: Panel writes many updates to Tornado's ``write_message`` itself
(holoviz/panel#1148, PR #1170), past Bokeh's handler, and Tornado sets no
``max_write_buffer_size`` on a websocket's stream, so only the protocol sees every message.
The protocol class is importable but not documented as an extension point; this test fails as
soon as Tornado changes what the subclass relies on (its constructor, ``params``,
``write_message``, how the handler makes its protocol, the ``stream`` that ``_drop_client``
closes), so that the bound is rechecked rather than silently bypassed.
"""

from __future__ import annotations

import inspect

import tornado.websocket as ws


def test_protocol13_constructor_and_params_are_what_bounded_writes_passes_on():
    assert list(inspect.signature(ws.WebSocketProtocol13.__init__).parameters) == [
        "self", "handler", "mask_outgoing", "params"]
    assert "self.params = params" in inspect.getsource(ws.WebSocketProtocol13.__init__)


def test_every_message_goes_through_protocol_write_message():
    assert list(inspect.signature(ws.WebSocketProtocol13.write_message).parameters)[:3] == ["self", "message", "binary"]
    # the handler's write_message hands the message to its protocol (so Panel's direct calls pass there)
    assert "self.ws_connection.write_message(message, binary=binary)" in inspect.getsource(ws.WebSocketHandler.write_message)


def test_the_handler_makes_its_protocol_in_get_websocket_protocol():
    src = inspect.getsource(ws.WebSocketHandler.get_websocket_protocol)
    assert "WebSocketProtocol13(self, False, params)" in src
    assert "get_websocket_protocol()" in inspect.getsource(ws.WebSocketHandler.get)


def test_the_protocol_owns_the_stream_that_a_stuck_client_has_closed():
    assert "self.stream = handler._detach_stream()" in inspect.getsource(ws.WebSocketProtocol13)
