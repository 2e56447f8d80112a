"""crl: the embodied CRL model of Freire et al. playing the Battle of the Exes, from Python.

The physics, the reactive layer and the loop run in Rust (the `crl._crl` extension module).
"""

from crl._crl import __version__

__all__ = ["__version__"]
