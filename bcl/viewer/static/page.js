// bcl view's page: the shared viewer (viewer.js) over one WebSocket to the server.
"use strict";

(() => {
  // Exposed for tests and the curious: the last frame's header and how many frames arrived.
  const record = (window.bclView = { frames: 0, last: null, info: null, errors: [] });
  // the start's token, from the URL bcl view printed, goes with the WebSocket's handshake
  const query = new URLSearchParams(location.search);
  const token = query.get("token") || "";
  // frames=jpeg|rgba8 in the page's URL picks the frames' encoding (default: raw RGBA8 on
  // loopback, JPEG across a network; jpeg suits an ssh tunnel, which looks like loopback)
  const frames = query.get("frames") ? `&frames=${encodeURIComponent(query.get("frames"))}` : "";
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}` +
                           `/ws?token=${encodeURIComponent(token)}${frames}`);
  ws.binaryType = "arraybuffer";
  // bclMount numbers each message and holds it to the server's sizes
  const send = (message) => {
    if (ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(message));
  };
  const viewer = bclMount(document.getElementById("app"), send, record);
  ws.onmessage = (event) => {
    if (typeof event.data === "string") {
      const msg = JSON.parse(event.data);
      if (msg.type === "info") viewer.info(msg); else viewer.message(msg);
      return;
    }
    // a frame: a big-endian uint32 n, n bytes of JSON header, the pixels (header.encoding)
    const view = new DataView(event.data);
    const n = view.getUint32(0);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(event.data, 4, n)));
    viewer.frame(header, new Uint8Array(event.data, 4 + n));
  };
  let opened = false;
  ws.onopen = () => { opened = true; };
  // a refused handshake (no token, or the server at its connection cap) never opens
  // the server's reason where it gave one (a message over its bound: docs/viewer.md)
  ws.onclose = (event) => viewer.status(opened ? "disconnected from the server" +
    (event.reason ? `: ${event.reason}` : "") :
    "the server refused the connection: open the URL bcl view printed (with its token), " +
    "or close other tabs if it serves too many");
})();
