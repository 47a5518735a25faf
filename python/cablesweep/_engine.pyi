"""Type stubs of the native binding (python/src/lib.rs); use the `cablesweep` functions."""

from typing import Optional, Sequence, Union

PAPER_EXAMPLE_TOML: str
__version__: str

def check(base: Optional[str], paths: Sequence[str]) -> None: ...
def evaluate(
    base: Optional[str],
    paths: Sequence[str],
    values: Sequence[float],
    metrics: Sequence[str],
    seeds: Optional[Sequence[int]],
    backend: str,
    threads: Optional[int],
) -> tuple[list[str], list[str], list[Union[list[float], list[Optional[str]]]]]: ...
def run(
    text: Optional[str], source: str, sets: Sequence[tuple[str, str]], backend: str
) -> tuple[str, str, str, str]: ...
def command(args: Sequence[str]) -> None: ...
def metric_names() -> list[str]: ...
def toml_of_json(json: str) -> str: ...
