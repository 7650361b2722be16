name: bcl
display_name: bcl BCC volumes
contributions:
  commands:
    - id: bcl.get_reader
      python_name: bcl.napari.reader:get_reader
      title: Open a BCC volume (sub-lattices a and b as image layers)
  readers:
    - command: bcl.get_reader
      filename_patterns: ["*.bcc.zarr"]
      accepts_directories: true
