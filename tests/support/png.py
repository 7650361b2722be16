"""Reading the viewer's PNG frames back, independently of its encoder."""
import tempfile

import numpy as np


def decode_png(data: bytes) -> np.ndarray:
    """An independent reader of the encoder's output: OpenImageIO, alpha left unassociated
    (as PNG stores it), through a temporary file since it reads files."""
    import OpenImageIO as oiio

    with tempfile.NamedTemporaryFile(suffix=".png") as f:
        f.write(data)
        f.flush()
        config = oiio.ImageSpec()
        config.attribute("oiio:UnassociatedAlpha", 1)
        inp = oiio.ImageInput.open(f.name, config)
        px = inp.read_image("uint8")
        inp.close()
    return px
