"""The committed stubs are what generate.py makes from the proto today."""

import importlib.util
import pathlib

HERE = pathlib.Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("generate", HERE / "generate.py")
generate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(generate)


def test_committed_stubs_are_fresh(tmp_path):
    generate.generate(tmp_path)
    for name in ("hexaslide_pb2.py", "hexaslide_pb2.pyi", "hexaslide_pb2_grpc.py"):
        fresh = (tmp_path / "hexaslide" / "v1" / name).read_text()
        committed = (HERE / "hexaslide" / "v1" / name).read_text()
        assert fresh == committed, f"hexaslide/v1/{name} is stale: run `python generate.py` in clients/python"
