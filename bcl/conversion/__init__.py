"""CC to BCC: the frequency-domain methods, the file-to-file pipeline, the out-of-core passes."""
