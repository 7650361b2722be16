"""bcl: BCC-lattice volume reconstruction and rendering in OpenCL, with a Python host."""
from setuptools import find_packages, setup

setup(
    name="bcl",
    version="0.1.0",
    description="OpenCL kernels for reconstructing volumes sampled on the BCC lattice",
    python_requires=">=3.10",
    packages=[*find_packages(include=["bcl", "bcl.*"]), "bcl.cl", "bcl.data"],
    # The kernel sources (cl/) and the shipped volume (data/) live at the top of the checkout
    # and are installed inside the package, so an installed bcl needs no checkout.
    package_dir={"bcl.cl": "cl", "bcl.data": "data"},
    package_data={"bcl.cl": ["*.h", "*.cl", "*/*.h", "*/*.cl", "*/*/*.cl"],
                  "bcl.data": ["*.md", "*.txt", "stent.bcc.zarr/**/*"],
                  "bcl.viewer": ["static/*"], "bcl.napari": ["napari.yaml"]},
    install_requires=["numpy>=1.24", "scipy>=1.10", "pyopencl>=2023.1", "OpenImageIO>=2.5",
                      "zarr>=3.0", "dask[array]>=2024.1", "distributed>=2024.1", "tqdm>=4.60",
                      "pynrrd>=1.0", "nibabel>=5.0", "pydicom>=2.4", "tifffile>=2023.1",
                      "scikit-image>=0.21", "matplotlib>=3.7"],
    extras_require={
        # the OME-Zarr interoperability tests: ome-zarr and ome-zarr-models open the files,
        # ngff-zarr ships the NGFF 0.5 JSON schemas (used offline with jsonschema) and writes
        # third-party inputs; npe2 validates the napari manifest and calls the reader;
        # jupyterlab and ipykernel run bcl.widget in a real JupyterLab (tests/viewer)
        "test": ["pytest>=7", "pytest-xdist>=3.5", "scipy>=1.10", "scikit-image>=0.21", "ruff>=0.6",
                 "hypothesis>=6.80", "ome-zarr>=0.12", "ome-zarr-models>=1.0",
                 "ngff-zarr>=0.50", "jsonschema>=4.18", "npe2>=0.7", "jupyterlab>=4.2",
                 "ipykernel>=6.29"],
        "bench": ["scipy>=1.10"],
        "peer": ["vtk>=9.3"],   # tools/bench_render.py's peer (VTK's CPU ray caster), optional
        # bcl view and its tests: the server, a browser driver for the real-browser test, and
        # anywidget for bcl.widget (Jupyter), simplejpeg for frames to clients across a network
        # (it drives Debian's chromium; Playwright's own browser download is not needed)
        "viewer": ["aiohttp>=3.9", "playwright>=1.40", "anywidget>=0.11", "simplejpeg>=1.7"],
        # the napari reader plugin (bcl/napari/; napari finds it through the entry point);
        # napari needs a Qt binding of your choice to show a window (e.g. napari[pyqt6])
        "napari": ["napari>=0.9", "npe2>=0.7"],
    },
    entry_points={"console_scripts": ["bcl=bcl.cli:main"],
                  "napari.manifest": ["bcl = bcl.napari:napari.yaml"]},
)
