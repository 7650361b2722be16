"""What the tests share: independent numpy/scipy references (written differently from the
kernels), every tolerance with its reasoning, and the test volumes."""
