import os
from typing import Any, Optional, Sequence, Union

_Path = Union[str, os.PathLike[str]]

def deform_to_files(scenario_path: _Path, output_dir: _Path, stem: str,
                    options: Optional[dict[str, Any]] = None) -> dict[str, Any]: ...
def run_batch(scenarios: Sequence[_Path], output_dir: _Path, scheduler: Optional[str] = None,
              workers: int = 2, *, tolerance: float = 1e-8, max_iterations: Optional[int] = None,
              accel: str = "lbfgs", backend: str = "cpu", mesh_root: _Path = "",
              extension: str = ".obj") -> dict[str, Any]: ...
def main(argv: Optional[Sequence[str]] = None) -> int: ...
