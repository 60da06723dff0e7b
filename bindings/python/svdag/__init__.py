"""svdag: read, write and query .svdag sparse voxel DAG files with numpy.

Quick start::

    import numpy as np, svdag
    coords = np.array([[1, 2, 3], [15, 15, 15]], dtype=np.uint32)
    colors = np.array([[255, 0, 0], [0, 0, 255]], dtype=np.uint8)
    svdag.build(coords, colors, depth=4).save("two.svdag", codec="zstd")
    with svdag.open("two.svdag") as r:
        r.contains(coords)             # array([ True,  True])
        r.colors_at(coords)            # the colours back, exactly
        r.colors_at(coords, level=0)   # the mean colour of the whole grid

Every libsvdag failure raises the :class:`svdag.Error` subclass of its C
result code (``svdag.errors``); the batched queries and all long work run
without the GIL. OpenVDB files convert through :func:`convert`,
:func:`from_openvdb` and :func:`to_openvdb`; pyopenvdb grids through
:func:`from_pyopenvdb` and :func:`to_pyopenvdb`.
"""

from . import _svdag
from ._builder import Builder, build, smallest_depth
from ._openvdb import (convert, from_openvdb, from_pyopenvdb, list_grids, openvdb_available,
                       to_openvdb, to_pyopenvdb)
from ._reader import NO_INDEX, Reader, info, open, open_prefix, reencode, validate
from .errors import *  # noqa: F401,F403  (the exception classes)
from .errors import BoundMissedWarning, Error, Result

__version__ = "1.0.0"
#: Version of the libsvdag compiled into this package.
LIBRARY_VERSION: str = _svdag.version()

__all__ = [
    "Builder", "build", "smallest_depth", "Reader", "open", "open_prefix", "info", "validate",
    "reencode",
    "NO_INDEX",
    "convert", "from_openvdb", "to_openvdb", "list_grids", "openvdb_available",
    "from_pyopenvdb", "to_pyopenvdb", "Error", "Result",
    "BoundMissedWarning",
    "LIBRARY_VERSION",
] + [name for name in dir() if name.endswith("Error") and name != "Error"]
