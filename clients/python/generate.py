"""Regenerates the gRPC stubs in hexaslide/v1/ from ../../proto with grpcio-tools.

Run it after changing the proto: python generate.py. The test tests/test_stubs.py fails when
the committed stubs differ from what this script makes.
"""

import pathlib
import sys

from grpc_tools import protoc

HERE = pathlib.Path(__file__).resolve().parent
PROTO = HERE.parent.parent / "proto"


def generate(out: pathlib.Path) -> None:
    """Writes hexaslide/v1/hexaslide_pb2.py, .pyi and _pb2_grpc.py under `out`."""
    import grpc_tools

    include = pathlib.Path(grpc_tools.__file__).parent / "_proto"
    args = [
        "grpc_tools.protoc",
        f"-I{PROTO}",
        f"-I{include}",
        f"--python_out={out}",
        f"--pyi_out={out}",
        f"--grpc_python_out={out}",
        "hexaslide/v1/hexaslide.proto",
    ]
    if protoc.main(args) != 0:
        sys.exit("protoc failed")


if __name__ == "__main__":
    generate(HERE)
