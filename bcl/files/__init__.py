"""Files: the BCC file, scan readers, image files, atomic writes, where shipped files are.
(Named `files`, not `io`: a tests/io/ mirror would shadow the standard library's io.)"""
