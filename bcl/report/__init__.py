"""`bcl report` and `bcl demo`: measuring (lookups, arithmetic, fps, accuracy), the report's
files, the paper's published numbers, timing."""
