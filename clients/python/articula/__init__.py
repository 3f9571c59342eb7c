"""Articula's Python client: articulad's depth stream as NumPy arrays.

articula.stream    DepthSubscriber, DepthFrame, the decoder (docs/FORMATS.md,
                   "Depth field on the wire")
articula.proto     the protobuf modules of proto/articula, generated at build
                   time (CMake target articula_python)

Use it from the build tree: PYTHONPATH=<build>/clients/python (clients/python/README.md).
"""

__version__ = "0.1.0"
