"""bcl's volume file (the "BCC file"; it stores CC volumes too), split by job: `layout`
(where everything is), `attributes` (the `bcl` attribute, made and checked), `output`
(which paths a write may take), `write`, `metadata` (a file opened and checked without its
samples), `read` (the samples, checked) and `rereads` (a file replaced while it is read)."""
