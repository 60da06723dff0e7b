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

Contents:

* writing: :func:`build` (numpy arrays to a finished :class:`Builder`),
  :class:`Builder` (parts, metadata, transform, LOD), :func:`smallest_depth`;
* reading: :func:`open` (a validated :class:`Reader`: ``contains``,
  ``colors_at``, ``attribute_index``, ``node_at``, ``voxels``,
  ``attributes``), :func:`open_prefix` (a streaming reader fed with
  ``append``), :func:`info`, :func:`validate`, :func:`reencode`;
* OpenVDB: :func:`convert`, :func:`from_openvdb`, :func:`to_openvdb`,
  :func:`list_grids` for files; :func:`from_pyopenvdb`,
  :func:`to_pyopenvdb` for pyopenvdb grids;
* records: summaries and statistics are typed records of
  :mod:`svdag.records` (``r.info.depth``), readable as mappings too
  (``r.info["depth"]``);
* errors: every libsvdag failure raises the :class:`Error` subclass of its
  C result code, carrying ``result``, ``rule`` (the spec rule, e.g.
  ``"CONT-011"``), ``offset`` (the byte in the file) and ``message``; the
  classes (``svdag.ChecksumError``, ``svdag.TruncatedError``, ...) are
  listed in :mod:`svdag.errors`. Arguments of the wrong type raise
  ``TypeError`` naming the expected type.

The batched queries and all long work run without the GIL.
"""

from . import _svdag
from ._builder import Builder, build, smallest_depth
from ._openvdb import (convert, from_openvdb, from_pyopenvdb, list_grids, openvdb_available,
                       to_openvdb, to_pyopenvdb)
from ._reader import NO_INDEX, Reader, info, open, open_prefix, reencode, validate
from .errors import *  # noqa: F401,F403  (the exception classes)
from . import records
from .errors import BoundMissedWarning, Error, Result

__version__ = "1.0.0"
#: Version of the libsvdag compiled into this package.
LIBRARY_VERSION: str = _svdag.version()

# What `from svdag import *` and help(svdag) show; the exception classes
# stay reachable as svdag.<Name>Error (help(svdag.errors) lists them), so that
# help(svdag) is not dozens of copies of BaseException's documentation.
__all__ = [
    "Builder", "build", "smallest_depth", "Reader", "open", "open_prefix", "info", "validate",
    "reencode", "NO_INDEX",
    "convert", "from_openvdb", "to_openvdb", "list_grids", "openvdb_available",
    "from_pyopenvdb", "to_pyopenvdb", "Error",
    "LIBRARY_VERSION",
]
