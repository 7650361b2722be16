"""bcl: BCC-lattice volume reconstruction and rendering in OpenCL, with a Python host."""
from setuptools import setup

setup(
    name="bcl",
    version="0.1.0",
    description="OpenCL kernels for reconstructing volumes sampled on the BCC lattice",
    python_requires=">=3.10",
    packages=["bcl", "bcl.cl", "bcl.cl.filters"],
    # The kernel sources live in the checkout's cl/ and are installed inside the package.
    package_dir={"bcl.cl": "cl", "bcl.cl.filters": "cl/filters"},
    package_data={"bcl.cl": ["*.h", "*.cl"], "bcl.cl.filters": ["*.cl"]},
    install_requires=["numpy>=1.24", "pyopencl>=2023.1"],
    extras_require={
        "test": ["pytest>=7", "scipy>=1.10"],
        "bench": ["scipy>=1.10"],
    },
    entry_points={"console_scripts": ["bcl=bcl.cli:main"]},
)
