"""The OME-NGFF 0.5 JSON schemas, used offline: the official schema files that the PyPI
package ngff-zarr ships (ngff_zarr/spec/0.5/schemas), every `$ref` resolved among them and
nothing fetched. jsonschema is imported at the first use (seconds: not at collection)."""
from __future__ import annotations

import json
from functools import cache
from importlib.resources import files
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import jsonschema

BASE = "https://ngff.openmicroscopy.org/0.5/schemas"


@cache
def validator(name: str = "image") -> jsonschema.Draft202012Validator:
    """A validator for the `attributes` of a zarr.json, against NGFF 0.5's `name`.schema."""
    import jsonschema
    import referencing
    from referencing.jsonschema import DRAFT202012

    folder = files("ngff_zarr") / "spec" / "0.5" / "schemas"
    docs = [json.loads(f.read_text()) for f in folder.iterdir() if f.name.endswith(".schema")]
    registry = referencing.Registry().with_resources(
        (doc["$id"], referencing.Resource.from_contents(doc, default_specification=DRAFT202012))
        for doc in docs)
    return jsonschema.Draft202012Validator(registry[f"{BASE}/{name}.schema"].contents,
                                           registry=registry)
