"""The interactive viewer (`bcl view`, docs/viewer.md): `core` holds the per-client state and
rendering shared by every front end; `server` is the web page's aiohttp side. Needs the
`bcl[viewer]` extra for the server."""
