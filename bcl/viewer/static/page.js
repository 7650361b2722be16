// bcl view's page: the shared viewer (viewer.js) over one WebSocket to the server.
"use strict";

(() => {
  // Exposed for tests and the curious: the last frame's header and how many frames arrived.
  const record = (window.bclView = { frames: 0, last: null, info: null, errors: [] });
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.binaryType = "arraybuffer";
  let nextId = 1;
  const send = (message) => {
    if (ws.readyState !== WebSocket.OPEN) return;
    message.id = nextId++;
    ws.send(JSON.stringify(message));
  };
  const viewer = bclMount(document.getElementById("app"), send, record);
  ws.onmessage = (event) => {
    if (typeof event.data === "string") {
      const msg = JSON.parse(event.data);
      if (msg.type === "info") viewer.info(msg); else viewer.message(msg);
      return;
    }
    // a frame: a big-endian uint32 n, n bytes of JSON header, the PNG
    const view = new DataView(event.data);
    const n = view.getUint32(0);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(event.data, 4, n)));
    viewer.frame(header, new Blob([new Uint8Array(event.data, 4 + n)], { type: "image/png" }));
  };
  ws.onclose = () => viewer.status("disconnected from the server");
})();
