"""Snapshots through the server never replace what is in the folder: a file of either name
of the pair, a dangling link, a link to a user's file, another server writing into the same
folder; every acknowledged snapshot is a complete pair."""
import asyncio
import json
import os

import pytest

import bcl

aiohttp = pytest.importorskip("aiohttp", reason="the bcl[viewer] extra is not installed")
from aiohttp.test_utils import TestClient, TestServer  # noqa: E402

from bcl.viewer.core import Viewer  # noqa: E402
from bcl.viewer.server import make_app  # noqa: E402
from support.png import decode_png  # noqa: E402
from support.viewer_access import ACCESS, connect  # noqa: E402

SIZE = [20, 16]


def make_viewer() -> Viewer:
    return Viewer(bcl.datasets.marschner_lobb(8), label="ML 8")


@pytest.fixture(scope="module")
def viewer():
    return make_viewer()


async def _take(client, count: int) -> list[dict]:
    """`count` snapshots over one WebSocket of `client`: the server's replies."""
    ws = await connect(client)
    await ws.receive(timeout=10)
    await ws.send_str(json.dumps({"type": "set", "size": SIZE}))
    for i in range(count):
        await ws.send_str(json.dumps({"type": "snapshot", "id": i}))
    replies = []
    while len(replies) < count:
        msg = await ws.receive(timeout=60)
        if msg.type == aiohttp.WSMsgType.TEXT:
            replies.append(json.loads(msg.data))
        elif msg.type != aiohttp.WSMsgType.BINARY:       # a frame is skipped; this is the end
            raise AssertionError(f"the server ended the socket: {msg}")
    await ws.close()
    return replies


def snapshots(viewers, folder, count: int = 1) -> list[dict]:
    """`count` snapshots from each of one server per viewer, all on `folder`, at once."""
    async def main():
        clients = [TestClient(TestServer(make_app(v, folder, ACCESS))) for v in viewers]
        for c in clients:
            await c.start_server()
        try:
            done = await asyncio.gather(*(_take(c, count) for c in clients))
        finally:
            for c in clients:
                await c.close()
        return [r for replies in done for r in replies]
    return asyncio.run(main())


def contents(folder) -> dict[str, object]:
    """Every entry of `folder`: a link's target, a file's bytes."""
    out = {}
    for name in sorted(os.listdir(folder)):
        p = folder / name
        out[name] = ("link", os.readlink(p)) if p.is_symlink() else p.read_bytes()
    return out


def assert_complete(reply, folder):
    """The reply names a pair in `folder`: a decodable PNG of the size, a camera file."""
    assert reply["type"] == "snapshot", reply
    image, meta = folder / os.path.basename(reply["image"]), folder / os.path.basename(
        reply["camera"])
    assert not image.is_symlink() and not meta.is_symlink()
    assert decode_png(image.read_bytes()).shape[:2] == (SIZE[1], SIZE[0])
    assert json.loads(meta.read_text())["size"] == SIZE


@pytest.mark.parametrize("taken", ["json", "png-dangling", "json-dangling", "png-to-user",
                                   "json-to-user"])
def test_a_taken_name_of_either_file_moves_the_pair_to_the_next_number(viewer, tmp_path,
                                                                       taken):
    user = tmp_path / "user"
    user.mkdir()
    (user / "notes.txt").write_bytes(b"the user's own file\n")
    folder = tmp_path / "shots"
    folder.mkdir()
    which, _, kind = taken.partition("-")
    name = folder / f"bcl-view-0001.{which}"
    if kind == "dangling":
        name.symlink_to(tmp_path / "nowhere" / "x")
    elif kind == "to-user":
        name.symlink_to(user / "notes.txt")
    else:
        name.write_bytes(b'{"mine": true}\n')
    before = contents(folder)
    (reply,) = snapshots([viewer], folder)
    assert_complete(reply, folder)
    assert reply["image"] == str(folder / "bcl-view-0002.png")
    after = contents(folder)
    assert {k: after[k] for k in before} == before          # the taken name untouched
    assert set(after) - set(before) == {"bcl-view-0002.png", "bcl-view-0002.json"}
    assert contents(user) == {"notes.txt": b"the user's own file\n"}


def test_two_servers_on_one_folder_keep_every_snapshot(tmp_path):
    count = 6
    replies = snapshots([make_viewer(), make_viewer()], tmp_path, count)
    assert len(replies) == 2 * count
    names = {r["image"] for r in replies}
    assert len(names) == 2 * count, sorted(names)
    for reply in replies:
        assert_complete(reply, tmp_path)
    assert sorted(os.listdir(tmp_path)) == sorted(
        f"bcl-view-{n:04d}.{ext}" for n in range(1, 2 * count + 1) for ext in ("png", "json"))


def test_a_snapshot_that_cannot_be_completed_leaves_nothing(viewer, tmp_path, monkeypatch):
    import bcl.viewer.snapshot as snapshot

    def fail(path, *args, **kwargs):
        raise ValueError(f"cannot write {path}: disk full")
    monkeypatch.setattr(snapshot, "write_text", fail)
    (reply,) = snapshots([viewer], tmp_path)
    assert reply["type"] == "error" and "disk full" in reply["message"]
    assert os.listdir(tmp_path) == []


def test_a_reservation_fills_only_its_own_placeholder(tmp_path):
    from bcl.files.atomic import reserve, write_text

    taken = reserve(tmp_path / "x.json")
    assert taken is not None and reserve(tmp_path / "x.json") is None
    (tmp_path / "x.json").unlink()
    (tmp_path / "x.json").write_text("another program's\n")     # swapped in behind our back
    with pytest.raises(ValueError, match="replaced by another program"):
        write_text(taken.path, "ours\n", place=taken.place)
    taken.release()
    assert (tmp_path / "x.json").read_text() == "another program's\n"
    assert os.listdir(tmp_path) == ["x.json"]
    assert reserve(tmp_path / "y.json").path.stat().st_size == 0
