// bcl.widget's front end (anywidget): the shared viewer (viewer.js, joined before this file)
// over the kernel's comm. Frames arrive as custom messages whose one buffer is the pixels
// in the header's encoding (a DataView or ArrayBuffer, as the comm delivers it).
// The record (last frame's header, frame count, errors) hangs on the cell's element as
// `bclView`, as the page's is window.bclView, for tests and the curious.

export default {
  render({ model, el }) {
    const send = (message) => model.send(message);   // numbered and size-checked by bclMount
    const record = (el.bclView = { frames: 0, last: null, info: null, errors: [] });
    const viewer = bclMount(el, send, record);
    model.on("msg:custom", (msg, buffers) => {
      if (msg.type === "frame") {
        const b = buffers[0];
        viewer.frame(msg, ArrayBuffer.isView(b) ?
          new Uint8Array(b.buffer, b.byteOffset, b.byteLength) : new Uint8Array(b));
      } else {
        viewer.message(msg);
      }
    });
    viewer.info(model.get("_info"));
  },
};
