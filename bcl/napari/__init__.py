"""The napari plugin (npe2 manifest `napari.yaml`, entry point `napari.manifest`, extra
`bcl[napari]`): a reader that opens a BCC file as one image layer per sub-lattice. napari
itself is imported nowhere here: the reader returns plain layer data."""
