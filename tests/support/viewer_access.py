"""The access a test's viewer server is started with (loopback Host names and a known token),
and the WebSocket a page with that token opens: shared by the server and snapshot tests."""
from bcl.viewer.access import Access

TOKEN = "test-token"
ACCESS = Access.for_host("127.0.0.1", token=TOKEN)


def connect(client, **kwargs):
    """The WebSocket of aiohttp's test `client`, with the token, as the page opens it."""
    return client.ws_connect(f"/ws?token={TOKEN}", **kwargs)
