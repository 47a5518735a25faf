"""Type stubs of the native binding (python/src/lib.rs); use the `cablesweep` functions."""

from typing import Optional, Sequence, Union

PAPER_EXAMPLE_TOML: str
__version__: str

class Evaluator:
    """A base scenario and the paths its points set."""

    def __init__(self, base: Optional[str], paths: Sequence[str]) -> None: ...
    @property
    def paths(self) -> list[str]: ...
    def evaluate(
        self,
        values: Sequence[float],
        metrics: Sequence[str],
        seeds: Optional[Sequence[int]] = None,
        backend: str = "cpu",
        threads: Optional[int] = None,
    ) -> tuple[list[str], list[str], list[Union[list[float], list[Optional[str]]]]]: ...

def run(
    text: Optional[str], source: str, sets: Sequence[tuple[str, str]], backend: str = "cpu"
) -> tuple[str, str, str, str]: ...
def command(args: Sequence[str]) -> None: ...
def metric_names() -> list[str]: ...
def toml_of_json(json: str) -> str: ...
