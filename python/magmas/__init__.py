"""magmas: optimal control of aerial-ground co-manipulation of flexible loads (MAGMaS).

Conventions: SI units, radians. q = [theta (n, rad); delta (m, modal)], u = [tau (n, N m);
lambda (k, N)]; vectors are 1-D float64 numpy arrays, time series are (samples, size) arrays.
Bad input raises ValueError with the library's message (key, value, what is expected);
solver outcomes are result objects with `status` and `message`, never exceptions.
"""
from ._magmas import *  # noqa: F401,F403
from ._magmas import __doc__ as _ext_doc  # noqa: F401
